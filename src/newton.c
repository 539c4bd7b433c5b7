/* Newton: Jacobian-free Newton-Krylov for a fixed point of the stroboscopic map, optionally with one parameter
   (newton.h). The SNES's function evaluates the map at the trial point (a failure is a domain error), forms
   F^p(x) - x and lets the client complete G; its Jacobian is a shell whose product is the map's frozen-step derivative
   D F^p v - v (strobe.c), completed by the client; its convergence test judges |F^p(x) - x| against |x|. */
#include <newton.h>
#include <io.h>

#define NEWTON_HIST 256 /* residuals kept per solve for the stagnation test */

struct _p_Newton {
  Strobe           strobe;
  PetscInt         m, nparam; /* the map's unknowns; 0 or 1 parameter after them */
  NewtonOps        ops;
  void            *ctx;
  SNES             snes;
  Mat              J;
  Vec              r, xbest, x0; /* the SNES's residual, the best iterate, the solve's start */
  const PetscReal *column;       /* dF/dlambda (the client's), for nparam = 1 */
  PetscReal        rtol, atol;
  PetscInt         stagnation; /* stop when this many iterations reduced the residual < 2x (0: never) */
  PetscBool        stop_on_signal, refine_on_stall, restart_best;
  /* the last evaluation that succeeded: y, F^p(x) - x, |x| and |F^p(x) - x|; valid: it is the last evaluation */
  PetscReal       *ylast, *glast, ynorm, gnorm;
  PetscBool        valid;
  PetscReal        best;      /* the lowest merit of the current try */
  PetscReal        fn[NEWTON_HIST];
  PetscBool        stagnated; /* the last try was stopped by the stagnation test */
  PetscInt         trial_failures;
  char             trial_failure[1024];
  PetscInt         its, lits, refinements; /* of the last NewtonSolve, over its tries */
};

PetscErrorCode NewtonCreate(Strobe strobe, PetscInt nparam, Newton *newton)
{
  Newton nk;
  KSP    ksp;
  PC     pc;

  PetscFunctionBeginUser;
  PetscCheck(nparam == 0 || nparam == 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "nparam %" PetscInt_FMT ": 0 or 1",
             nparam);
  PetscCall(PetscCalloc1(1, &nk));
  nk->strobe = strobe;
  nk->nparam = nparam;
  nk->rtol   = 1e-8;
  nk->atol   = 1e-10;
  /* the defaults the options may change: Newton's own test decides convergence, GMRES without preconditioner */
  PetscCall(SNESCreate(PETSC_COMM_SELF, &nk->snes));
  PetscCall(SNESSetTolerances(nk->snes, 0, 0, 1e-14, 50, 100000));
  PetscCall(SNESGetKSP(nk->snes, &ksp));
  PetscCall(KSPSetType(ksp, KSPGMRES));
  PetscCall(KSPSetTolerances(ksp, 1e-10, 1e-50, PETSC_DEFAULT, 200));
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PCSetType(pc, PCNONE));
  *newton = nk;
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonSetOptionsPrefix(Newton nk, const char prefix[])
{
  PetscFunctionBeginUser;
  PetscCall(SNESSetOptionsPrefix(nk->snes, prefix));
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonSetOps(Newton nk, const NewtonOps *ops, void *ctx)
{
  PetscFunctionBeginUser;
  nk->ops = *ops;
  nk->ctx = ctx;
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonSetStrobe(Newton nk, Strobe strobe)
{
  PetscFunctionBeginUser;
  nk->strobe = strobe;
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonSetTolerances(Newton nk, PetscReal rtol, PetscReal atol)
{
  PetscFunctionBeginUser;
  nk->rtol = rtol;
  nk->atol = atol;
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonSetMaxIterations(Newton nk, PetscInt maxit)
{
  PetscFunctionBeginUser;
  PetscCall(SNESSetTolerances(nk->snes, 0, 0, 1e-14, maxit, 100000));
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonSetStagnation(Newton nk, PetscInt k)
{
  PetscFunctionBeginUser;
  nk->stagnation = k;
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonSetStopOnSignal(Newton nk, PetscBool flg)
{
  PetscFunctionBeginUser;
  nk->stop_on_signal = flg;
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonSetRefineOnStall(Newton nk, PetscBool flg)
{
  PetscFunctionBeginUser;
  nk->refine_on_stall = flg;
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonSetRestartFromBest(Newton nk, PetscBool flg)
{
  PetscFunctionBeginUser;
  nk->restart_best = flg;
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonSetParameterColumn(Newton nk, const PetscReal col[])
{
  PetscFunctionBeginUser;
  nk->column = col;
  PetscFunctionReturn(0);
}

/* G(y): the map at the trial point (a failure is a domain error: the line search backs off, or the step is refused),
   F^p(x) - x kept as the last evaluation, then the client's completion; the best iterate by the client's merit. */
static PetscErrorCode FormFunction(SNES snes, Vec Y, Vec G, void *ctx)
{
  Newton             nk = (Newton)ctx;
  const PetscScalar *y;
  PetscScalar       *g;
  PetscReal          gx = 0, xn = 0, merit;
  PetscBool          ok = PETSC_TRUE;

  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(Y, &y));
  if (nk->ops.prepare) PetscCall(nk->ops.prepare(nk->ctx, y, &ok));
  if (!ok) {
    PetscCall(VecRestoreArrayRead(Y, &y));
    PetscCall(SNESSetFunctionDomainError(snes));
    PetscFunctionReturn(0);
  }
  PetscCall(VecGetArrayWrite(G, &g));
  PetscCall(StrobeTryApply(nk->strobe, y, g, &ok, nk->trial_failure, sizeof(nk->trial_failure)));
  if (!ok) {
    nk->trial_failures++;
    nk->valid = PETSC_FALSE;
    PetscCall(VecRestoreArrayWrite(G, &g));
    PetscCall(VecRestoreArrayRead(Y, &y));
    PetscCall(SNESSetFunctionDomainError(snes));
    PetscFunctionReturn(0);
  }
  for (PetscInt k = 0; k < nk->m; k++) {
    g[k] -= y[k];
    nk->glast[k] = g[k];
    gx += g[k] * g[k];
    xn += y[k] * y[k];
  }
  PetscCall(PetscArraycpy(nk->ylast, y, nk->m + nk->nparam));
  nk->gnorm = PetscSqrtReal(gx);
  nk->ynorm = PetscSqrtReal(xn);
  nk->valid = PETSC_TRUE;
  merit     = nk->gnorm;
  if (nk->ops.residual) PetscCall(nk->ops.residual(nk->ctx, y, g, &merit));
  if (merit < nk->best) {
    nk->best = merit;
    PetscCall(VecCopy(Y, nk->xbest));
  }
  PetscCall(VecRestoreArrayWrite(G, &g));
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscFunctionReturn(0);
}

/* The client's linearization at the iterate, or the map's steps recorded there (evaluated anew where the iterate is
   not the last point evaluated); the shell then differentiates the frozen map. */
static PetscErrorCode FormJacobian(SNES snes, Vec Y, Mat A, Mat P, void *ctx)
{
  Newton             nk = (Newton)ctx;
  const PetscScalar *y;
  PetscBool          same = nk->valid;

  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(Y, &y));
  if (nk->ops.linearize) {
    PetscCall(nk->ops.linearize(nk->ctx, y));
    PetscCall(VecRestoreArrayRead(Y, &y));
    PetscFunctionReturn(0);
  }
  for (PetscInt k = 0; same && k < nk->m + nk->nparam; k++) same = (PetscBool)(y[k] == nk->ylast[k]);
  if (same) PetscCall(StrobeRecordAt(nk->strobe, y));
  PetscCall(VecRestoreArrayRead(Y, &y));
  if (!same) PetscCall(FormFunction(snes, Y, nk->r, nk));
  PetscFunctionReturn(0);
}

/* J (v [, nu]) = D F^p v - v [+ dF/dlambda nu], completed by the client */
static PetscErrorCode JacobianMult(Mat A, Vec V, Vec W)
{
  Newton             nk;
  const PetscScalar *v;
  PetscScalar       *w;

  PetscFunctionBeginUser;
  PetscCall(MatShellGetContext(A, &nk));
  PetscCall(VecGetArrayRead(V, &v));
  PetscCall(VecGetArrayWrite(W, &w));
  PetscCall(StrobeDerivative(nk->strobe, v, w));
  if (nk->nparam)
    for (PetscInt k = 0; k < nk->m; k++) w[k] += nk->column[k] * v[nk->m] - v[k];
  else
    for (PetscInt k = 0; k < nk->m; k++) w[k] -= v[k];
  if (nk->ops.product) PetscCall(nk->ops.product(nk->ctx, v, w));
  PetscCall(VecRestoreArrayWrite(W, &w));
  PetscCall(VecRestoreArrayRead(V, &v));
  PetscFunctionReturn(0);
}

/* Converged when |F^p(x) - x| <= rtol |x| or <= atol (the norms the client says); stopped when the last `stagnation`
   iterations reduced the residual less than 2x (it sits at the map's noise floor, or Newton is lost: each further
   iteration costs a GMRES solve of maps and gains nothing), or on SIGINT/SIGTERM where asked. */
static PetscErrorCode Converged(SNES snes, PetscInt it, PetscReal xnorm, PetscReal snorm, PetscReal fnorm,
                                SNESConvergedReason *reason, void *ctx)
{
  Newton    nk   = (Newton)ctx;
  PetscBool test = PETSC_TRUE;

  PetscFunctionBeginUser;
  PetscCall(SNESConvergedDefault(snes, it, xnorm, snorm, fnorm, reason, NULL));
  if (it == 0 && nk->valid) xnorm = nk->ynorm; /* SNES passes xnorm = 0 before the first step */
  if (nk->ops.norms) PetscCall(nk->ops.norms(nk->ctx, it, &xnorm, &fnorm, &test));
  if (*reason == SNES_CONVERGED_ITERATING && test) {
    if (fnorm <= nk->rtol * xnorm) *reason = SNES_CONVERGED_FNORM_RELATIVE;
    else if (fnorm <= nk->atol) *reason = SNES_CONVERGED_FNORM_ABS;
  }
  if (it < NEWTON_HIST) nk->fn[it] = fnorm;
  if (*reason == SNES_CONVERGED_ITERATING && nk->stagnation > 0 && it >= nk->stagnation && it < NEWTON_HIST &&
      fnorm > 0.5 * nk->fn[it - nk->stagnation]) {
    nk->stagnated = PETSC_TRUE;
    *reason       = SNES_DIVERGED_LOCAL_MIN;
  }
  if (*reason == SNES_CONVERGED_ITERATING && nk->stop_on_signal && IOInterrupted())
    *reason = SNES_DIVERGED_FUNCTION_COUNT; /* SIGINT/SIGTERM: the best iterate is kept */
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonSetFromOptions(Newton nk)
{
  PetscFunctionBeginUser;
  PetscCall(SNESSetFromOptions(nk->snes));
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonSetUp(Newton nk)
{
  PetscInt n;

  PetscFunctionBeginUser;
  PetscCheck(!nk->r, PETSC_COMM_SELF, PETSC_ERR_ORDER, "NewtonSetUp() called twice");
  PetscCall(StrobeGetSize(nk->strobe, &nk->m));
  n = nk->m + nk->nparam;
  PetscCall(PetscMalloc2(n, &nk->ylast, nk->m, &nk->glast));
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, n, &nk->r));
  PetscCall(VecDuplicate(nk->r, &nk->xbest));
  PetscCall(VecDuplicate(nk->r, &nk->x0));
  PetscCall(MatCreateShell(PETSC_COMM_SELF, n, n, n, n, nk, &nk->J));
  PetscCall(MatShellSetOperation(nk->J, MATOP_MULT, (void (*)(void))JacobianMult));
  PetscCall(SNESSetFunction(nk->snes, nk->r, FormFunction, nk));
  PetscCall(SNESSetJacobian(nk->snes, nk->J, nk->J, FormJacobian, nk));
  PetscCall(SNESSetConvergenceTest(nk->snes, Converged, nk, NULL));
  PetscFunctionReturn(0);
}

/* The products' step refined after a failed solve (false at its floor, or with the map's tangent, which has none) */
static PetscErrorCode Refine(Newton nk, PetscBool linear, PetscBool *refined)
{
  PetscFunctionBeginUser;
  PetscCall(StrobeRefineDerivativeStep(nk->strobe, refined));
  if (*refined && nk->ops.refined) PetscCall(nk->ops.refined(nk->ctx, linear));
  PetscFunctionReturn(0);
}

/* SNESSolve from y; where GMRES failed on the products (or, with NewtonSetRefineOnStall, Newton stalled on the steps
   they gave, unless the line search failed because the map failed at its trial points), their step is refined and
   the solve repeated, from the start or the best iterate of the failed try. */
PetscErrorCode NewtonSolve(Newton nk, Vec y)
{
  SNESConvergedReason reason;

  PetscFunctionBeginUser;
  nk->its = nk->lits = nk->refinements = 0;
  PetscCall(VecCopy(y, nk->x0));
  for (;;) {
    PetscInt  i1, l1;
    PetscBool refined = PETSC_FALSE, stalled;
    nk->valid          = PETSC_FALSE;
    nk->best           = PETSC_MAX_REAL;
    nk->trial_failures = 0;
    nk->stagnated      = PETSC_FALSE;
    PetscCall(VecCopy(y, nk->xbest));
    PetscCall(SNESSolve(nk->snes, NULL, y));
    PetscCall(SNESGetConvergedReason(nk->snes, &reason));
    PetscCall(SNESGetIterationNumber(nk->snes, &i1));
    PetscCall(SNESGetLinearSolveIterations(nk->snes, &l1));
    nk->its += i1;
    nk->lits += l1;
    stalled = (PetscBool)(reason == SNES_DIVERGED_LOCAL_MIN ||
                          (reason == SNES_DIVERGED_LINE_SEARCH && !nk->trial_failures));
    if (reason == SNES_DIVERGED_LINEAR_SOLVE || (nk->refine_on_stall && stalled))
      PetscCall(Refine(nk, PETSC_FALSE, &refined));
    if (!refined) break;
    nk->refinements++;
    PetscCall(VecCopy(nk->restart_best ? nk->xbest : nk->x0, y));
  }
  PetscFunctionReturn(0);
}

/* J x = b by the SNES's KSP; refine: where GMRES fails, the products' step is refined and the solve repeated */
PetscErrorCode NewtonSolveLinear(Newton nk, Vec b, Vec x, PetscBool refine, KSPConvergedReason *reason)
{
  KSP ksp;

  PetscFunctionBeginUser;
  PetscCall(SNESGetKSP(nk->snes, &ksp));
  PetscCall(KSPSetOperators(ksp, nk->J, nk->J));
  for (;;) {
    PetscBool refined = PETSC_FALSE;
    PetscCall(KSPSolve(ksp, b, x));
    PetscCall(KSPGetConvergedReason(ksp, reason));
    if (refine && *reason < 0) PetscCall(Refine(nk, PETSC_TRUE, &refined));
    if (!refined) break;
  }
  PetscFunctionReturn(0);
}

/* G(y) outside a solve (a failure of the map counts as a trial failure) */
PetscErrorCode NewtonComputeFunction(Newton nk, Vec y, Vec g)
{
  PetscFunctionBeginUser;
  PetscCall(FormFunction(nk->snes, y, g, nk));
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonGetSNES(Newton nk, SNES *snes)
{
  PetscFunctionBeginUser;
  *snes = nk->snes;
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonGetKSP(Newton nk, KSP *ksp)
{
  PetscFunctionBeginUser;
  PetscCall(SNESGetKSP(nk->snes, ksp));
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonGetConvergedReason(Newton nk, SNESConvergedReason *reason)
{
  PetscFunctionBeginUser;
  PetscCall(SNESGetConvergedReason(nk->snes, reason));
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonGetIterations(Newton nk, PetscInt *newton, PetscInt *gmres)
{
  PetscFunctionBeginUser;
  if (newton) *newton = nk->its;
  if (gmres) *gmres = nk->lits;
  PetscFunctionReturn(0);
}

/* The last evaluation that succeeded: y (m + nparam), F^p(x) - x (m), |x| and |F^p(x) - x|; valid false when a later
   trial failed or no point of this try was evaluated yet */
PetscErrorCode NewtonGetLastEvaluation(Newton nk, const PetscReal **y, const PetscReal **g, PetscReal *ynorm,
                                       PetscReal *gnorm, PetscBool *valid)
{
  PetscFunctionBeginUser;
  if (y) *y = nk->ylast;
  if (g) *g = nk->glast;
  if (ynorm) *ynorm = nk->ynorm;
  if (gnorm) *gnorm = nk->gnorm;
  if (valid) *valid = nk->valid;
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonGetBest(Newton nk, PetscReal *merit, Vec *y)
{
  PetscFunctionBeginUser;
  if (merit) *merit = nk->best;
  if (y) *y = nk->xbest;
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonGetTrialFailures(Newton nk, PetscInt *n, const char **last)
{
  PetscFunctionBeginUser;
  if (n) *n = nk->trial_failures;
  if (last) *last = nk->trial_failure;
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonGetStagnated(Newton nk, PetscBool *flg)
{
  PetscFunctionBeginUser;
  *flg = nk->stagnated;
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonView(Newton nk, PetscViewer v)
{
  PetscFunctionBeginUser;
  PetscCall(PetscViewerASCIIPrintf(v,
                                   "Newton-Krylov on %" PetscInt_FMT " map unknowns%s: rtol %g, atol %g, stagnation "
                                   "%" PetscInt_FMT "\n",
                                   nk->m, nk->nparam ? " and a parameter" : "", (double)nk->rtol, (double)nk->atol,
                                   nk->stagnation));
  PetscCall(PetscViewerASCIIPrintf(v,
                                   "  last solve: %" PetscInt_FMT " Newton, %" PetscInt_FMT " GMRES iterations, "
                                   "%" PetscInt_FMT " step refinement(s), %" PetscInt_FMT " trial failure(s)\n",
                                   nk->its, nk->lits, nk->refinements, nk->trial_failures));
  PetscCall(PetscViewerASCIIPushTab(v));
  PetscCall(SNESView(nk->snes, v));
  PetscCall(PetscViewerASCIIPopTab(v));
  PetscFunctionReturn(0);
}

PetscErrorCode NewtonDestroy(Newton *newton)
{
  Newton nk = *newton;

  PetscFunctionBeginUser;
  if (!nk) PetscFunctionReturn(0);
  PetscCall(SNESDestroy(&nk->snes));
  PetscCall(MatDestroy(&nk->J));
  PetscCall(VecDestroy(&nk->r));
  PetscCall(VecDestroy(&nk->xbest));
  PetscCall(VecDestroy(&nk->x0));
  PetscCall(PetscFree2(nk->ylast, nk->glast));
  PetscCall(PetscFree(nk));
  *newton = NULL;
  PetscFunctionReturn(0);
}

/* The continuation's corrector: the bordered system G(y) = (F^p(x; e^lambda) - x, b.W (y - y_pred)) solved by a SNES
   on a matrix-free Jacobian, the unit tangent from the same bordered Jacobian, and the evaluation of a corrected point
   (curvature, multipliers). */
#include <private/continuationimpl.h>
#include <private/filamentimpl.h>

PetscErrorCode ContSetLambda(Continuation c, PetscReal lam)
{
  PetscFunctionBeginUser;
  PetscCall(FilamentSetMu(c->fil, PetscExpReal(lam)));
  PetscFunctionReturn(0);
}

PetscErrorCode ContFormFunction(SNES snes, Vec Yv, Vec Gv, void *ctx)
{
  Continuation       c = (Continuation)ctx;
  const PetscScalar *y;
  PetscScalar       *g;
  PetscReal          gx = 0, xn = 0;

  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(Yv, &y));
  if (y[c->m] < PetscLogReal(c->mu_min) - 1 || y[c->m] > PetscLogReal(c->mu_max) + 1 || PetscIsInfOrNanReal(y[c->m])) {
    /* far outside the requested range (a wild Newton step): never integrate there, the line search backs off */
    PetscCall(VecRestoreArrayRead(Yv, &y));
    PetscCall(SNESSetFunctionDomainError(snes));
    PetscFunctionReturn(0);
  }
  PetscCall(VecGetArrayWrite(Gv, &g));
  PetscCall(ContSetLambda(c, y[c->m]));
  { /* a map that fails at a trial point (a wild Newton step: the N = 256 switch at 5.507e5 tried a shape with a
       bond strain of 10) is a domain error: the line search backs off or the step is refused, not an abort */
    PetscBool ok;
    PetscCall(StrobeTryApply(CurStrobe(c), y, g, &ok, c->trial_failure, sizeof(c->trial_failure)));
    if (!ok) {
      c->trial_failures++;
      c->lin_valid = PETSC_FALSE;
      PetscCall(VecRestoreArrayWrite(Gv, &g));
      PetscCall(VecRestoreArrayRead(Yv, &y));
      PetscCall(SNESSetFunctionDomainError(snes));
      PetscFunctionReturn(0);
    }
  }
  for (PetscInt k = 0; k < c->m; k++) {
    g[k] -= y[k];
    gx += g[k] * g[k];
    xn += y[k] * y[k];
    c->tmp[k] = y[k] - c->ypred[k];
  }
  c->tmp[c->m] = y[c->m] - c->ypred[c->m];
  g[c->m]      = WDot(c, c->border, c->tmp);
  c->gx        = PetscSqrtReal(gx);
  c->xn        = PetscSqrtReal(xn);
  c->glam      = g[c->m];
  c->lin_valid = PETSC_FALSE;
  PetscCall(VecRestoreArrayWrite(Gv, &g));
  PetscCall(VecRestoreArrayRead(Yv, &y));
  PetscFunctionReturn(0);
}

/* The linearisation at y: steps recorded at (x, mu) and dF/dlambda there (frozen steps, central difference). */
PetscErrorCode ContLinearize(Continuation c, const PetscReal y[])
{
  const PetscInt m    = c->m;
  Strobe         s    = CurStrobe(c);
  PetscBool      same = c->lin_valid;

  PetscFunctionBeginUser;
  for (PetscInt k = 0; same && k <= m; k++) same = (PetscBool)(c->ylin[k] == y[k]);
  if (same) PetscFunctionReturn(0);
  PetscCall(ContSetLambda(c, y[m]));
  PetscCall(StrobeRecordAt(s, y));
  PetscCall(ContSetLambda(c, y[m] + c->fd_h));
  PetscCall(StrobeApplyFrozen(s, y, c->tmp));
  PetscCall(ContSetLambda(c, y[m] - c->fd_h));
  PetscCall(StrobeApplyFrozen(s, y, c->tmp2));
  PetscCall(ContSetLambda(c, y[m]));
  for (PetscInt k = 0; k < m; k++) c->dfdlambda[k] = (c->tmp[k] - c->tmp2[k]) / (2 * c->fd_h);
  PetscCall(PetscArraycpy(c->ylin, y, m + 1));
  c->lin_valid = PETSC_TRUE;
  PetscFunctionReturn(0);
}

static PetscErrorCode FormJacobian(SNES snes, Vec Yv, Mat A, Mat P, void *ctx)
{
  Continuation       c = (Continuation)ctx;
  const PetscScalar *y;

  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(Yv, &y));
  PetscCall(ContLinearize(c, y));
  PetscCall(VecRestoreArrayRead(Yv, &y));
  PetscFunctionReturn(0);
}

/* [v; nu] -> [D F^p v - v + dF/dlambda nu; b.W (v, nu)] */
static PetscErrorCode JacobianMult(Mat A, Vec V, Vec Yv)
{
  Continuation       c;
  const PetscScalar *v;
  PetscScalar       *y;

  PetscFunctionBeginUser;
  PetscCall(MatShellGetContext(A, &c));
  PetscCall(VecGetArrayRead(V, &v));
  PetscCall(VecGetArrayWrite(Yv, &y));
  PetscCall(StrobeDerivative(CurStrobe(c), v, y));
  for (PetscInt k = 0; k < c->m; k++) y[k] += c->dfdlambda[k] * v[c->m] - v[k];
  y[c->m] = WDot(c, c->border, v);
  PetscCall(VecRestoreArrayWrite(Yv, &y));
  PetscCall(VecRestoreArrayRead(V, &v));
  PetscFunctionReturn(0);
}

static PetscErrorCode Converged(SNES snes, PetscInt it, PetscReal xnorm, PetscReal snorm, PetscReal fnorm,
                                SNESConvergedReason *reason, void *ctx)
{
  Continuation c = (Continuation)ctx;

  PetscFunctionBeginUser;
  PetscCall(SNESConvergedDefault(snes, it, xnorm, snorm, fnorm, reason, NULL));
  if (*reason == SNES_CONVERGED_ITERATING && PetscAbsReal(c->glam) <= 1e-10) {
    if (c->gx <= c->rtol * c->xn) *reason = SNES_CONVERGED_FNORM_RELATIVE;
    else if (c->gx <= c->atol) *reason = SNES_CONVERGED_FNORM_ABS;
  }
  PetscFunctionReturn(0);
}

/* The corrector's work arrays and its solver: SNES (prefix -cont_) on the shell Jacobian, unpreconditioned GMRES. */
PetscErrorCode ContCorrectorSetUp(Continuation c)
{
  PetscFunctionBeginUser;
  PetscCall(PetscMalloc6(c->m + 1, &c->ypred, c->m + 1, &c->border, c->m, &c->dfdlambda, c->m + 1, &c->ylin, c->m + 1,
                         &c->tmp, c->m + 1, &c->tmp2));
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, c->m + 1, &c->Y));
  PetscCall(VecDuplicate(c->Y, &c->G));
  PetscCall(VecDuplicate(c->Y, &c->Z));
  PetscCall(VecDuplicate(c->Y, &c->E));
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, c->m, &c->Xm));
  PetscCall(MatCreateShell(PETSC_COMM_SELF, c->m + 1, c->m + 1, c->m + 1, c->m + 1, c, &c->J));
  PetscCall(MatShellSetOperation(c->J, MATOP_MULT, (void (*)(void))JacobianMult));
  PetscCall(SNESCreate(PETSC_COMM_SELF, &c->snes));
  PetscCall(SNESSetOptionsPrefix(c->snes, "cont_"));
  PetscCall(SNESSetFunction(c->snes, c->G, ContFormFunction, c));
  PetscCall(SNESSetJacobian(c->snes, c->J, c->J, FormJacobian, c));
  PetscCall(SNESSetConvergenceTest(c->snes, Converged, c, NULL));
  PetscCall(SNESSetTolerances(c->snes, 0, 0, 1e-14, c->max_newton, 100000));
  PetscCall(SNESGetKSP(c->snes, &c->ksp));
  PetscCall(KSPSetType(c->ksp, KSPGMRES));
  PetscCall(KSPSetTolerances(c->ksp, 1e-10, 1e-50, PETSC_DEFAULT, 200));
  {
    PC pc;
    PetscCall(KSPGetPC(c->ksp, &pc));
    PetscCall(PCSetType(pc, PCNONE));
  }
  PetscCall(SNESSetFromOptions(c->snes));
  PetscFunctionReturn(0);
}

/* GMRES failed in a corrector or tangent solve at log mu lam: the products' step is refined for the rest of the
   branch (StrobeRefineDerivativeStep, which says why; -orbit_fd_h_min) and the solve is repeated. *refined: false at
   the floor, and the failure stands. */
static PetscErrorCode RefineProducts(Continuation c, const char *what, PetscReal lam, PetscBool *refined)
{
  PetscReal h;

  PetscFunctionBeginUser;
  PetscCall(StrobeRefineDerivativeStep(CurStrobe(c), refined));
  if (!*refined) PetscFunctionReturn(0);
  PetscCall(StrobeGetDerivativeStep(CurStrobe(c), &h));
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "  cont: GMRES failed in the %s solve at mu = %.6e; the products D F^p v are now central "
                        "differences at relative step %g on this branch (-orbit_fd_h_min), and the solve is repeated\n",
                        what, (double)PetscExpReal(lam), (double)h));
  PetscFunctionReturn(0);
}

/* The corrector from the prediction y0 + s d with border b; on success y holds the point. A corrector that moved the
   point farther from the prediction than maxcorr times the step jumped to another branch and is refused: on a smooth
   branch that distance is O(s^2) (0.06-0.09 s on the N = 256 shape branch), while the jump from the buckled orbit at
   5.5e5 onto a straight rod that 0.5 catches was 0.73 s, which a bound of 1 lets through. */
PetscErrorCode ContCorrect(Continuation c, const PetscReal y0[], const PetscReal d[], PetscReal s, const PetscReal b[],
                           PetscReal maxcorr, PetscReal y[], PetscInt *its, PetscBool *ok)
{
  SNESConvergedReason reason;
  PetscScalar        *a;

  PetscFunctionBeginUser;
  *its = 0;
  for (PetscInt k = 0; k <= c->m; k++) c->ypred[k] = y0[k] + s * d[k];
  PetscCall(PetscArraycpy(c->border, b, c->m + 1));
  PetscCall(VecGetArrayWrite(c->Y, &a));
  PetscCall(PetscArraycpy(a, c->ypred, c->m + 1));
  PetscCall(VecRestoreArrayWrite(c->Y, &a));
  *ok               = PETSC_FALSE;
  c->trial_failures = 0;
  c->refusal[0]     = 0;
  /* far outside the requested range: not worth a solve */
  if (c->ypred[c->m] < PetscLogReal(c->mu_min) - 1 || c->ypred[c->m] > PetscLogReal(c->mu_max) + 1) {
    PetscCall(PetscStrcpy(c->refusal, "the prediction is far outside -cont_mu_min/-cont_mu_max"));
    PetscFunctionReturn(0);
  }
  for (;;) {
    PetscBool refined = PETSC_FALSE;
    PetscCall(SNESSolve(c->snes, NULL, c->Y));
    PetscCall(SNESGetConvergedReason(c->snes, &reason));
    PetscCall(SNESGetIterationNumber(c->snes, its));
    if (reason == SNES_DIVERGED_LINEAR_SOLVE) PetscCall(RefineProducts(c, "corrector", c->ypred[c->m], &refined));
    if (!refined) break;
    PetscCall(VecGetArrayWrite(c->Y, &a)); /* the same step again from its prediction */
    PetscCall(PetscArraycpy(a, c->ypred, c->m + 1));
    PetscCall(VecRestoreArrayWrite(c->Y, &a));
    c->trial_failures = 0;
  }
  *ok = (PetscBool)(reason > 0);
  if (!*ok && c->trial_failures)
    PetscCall(PetscSNPrintf(c->refusal, sizeof(c->refusal),
                            "the map failed at %" PetscInt_FMT " trial point(s), the last: %s", c->trial_failures,
                            c->trial_failure));
  else if (!*ok)
    PetscCall(PetscSNPrintf(c->refusal, sizeof(c->refusal), "not converged: %s", SNESConvergedReasons[reason]));
  PetscCall(VecGetArrayRead(c->Y, (const PetscScalar **)&a));
  PetscCall(PetscArraycpy(y, a, c->m + 1));
  PetscCall(VecRestoreArrayRead(c->Y, (const PetscScalar **)&a));
  if (*ok) {
    PetscReal dist;
    for (PetscInt k = 0; k <= c->m; k++) c->tmp2[k] = y[k] - c->ypred[k];
    const PetscReal step = PetscAbsReal(s) * PetscSqrtReal(WDot(c, d, d));
    dist                 = PetscSqrtReal(WDot(c, c->tmp2, c->tmp2));
    if (dist > PetscMax(maxcorr * step, c->ds_min)) {
      *ok = PETSC_FALSE;
      PetscCall(PetscSNPrintf(c->refusal, sizeof(c->refusal), "jumped %.2f steps", (double)(dist / step)));
      if (c->monitor)
        PetscCall(PetscPrintf(PETSC_COMM_SELF,
                              "  cont: the corrector moved the point %.2f steps from the prediction at mu = %.6e "
                              "(-cont_max_correction %g): a jump\n",
                              (double)(dist / step), (double)PetscExpReal(y[c->m]), (double)maxcorr));
    }
  }
  PetscFunctionReturn(0);
}

/* The unit (W-norm) tangent at y: [D_x G; b^T W] t = e_{m+1}, so that b.W t > 0 keeps the orientation of b. */
PetscErrorCode ContTangent(Continuation c, const PetscReal y[], const PetscReal b[], PetscReal t[], PetscBool *ok)
{
  KSPConvergedReason reason;
  const PetscScalar *z;
  PetscReal          nrm;

  PetscFunctionBeginUser;
  PetscCall(ContLinearize(c, y));
  PetscCall(PetscArraycpy(c->border, b, c->m + 1));
  PetscCall(VecSet(c->E, 0));
  PetscCall(VecSetValue(c->E, c->m, 1, INSERT_VALUES));
  PetscCall(VecAssemblyBegin(c->E));
  PetscCall(VecAssemblyEnd(c->E));
  PetscCall(KSPSetOperators(c->ksp, c->J, c->J));
  for (;;) {
    PetscBool refined = PETSC_FALSE;
    PetscCall(KSPSolve(c->ksp, c->E, c->Z));
    PetscCall(KSPGetConvergedReason(c->ksp, &reason));
    if (reason < 0) PetscCall(RefineProducts(c, "tangent", y[c->m], &refined));
    if (!refined) break;
  }
  *ok = (PetscBool)(reason > 0);
  if (!*ok) {
    PetscCall(PetscInfo(c->snes, "tangent solve failed at mu = %g: %s\n", (double)PetscExpReal(y[c->m]),
                        KSPConvergedReasons[reason]));
    PetscFunctionReturn(0);
  }
  PetscCall(VecGetArrayRead(c->Z, &z));
  PetscCall(PetscArraycpy(t, z, c->m + 1));
  PetscCall(VecRestoreArrayRead(c->Z, &z));
  nrm = PetscSqrtReal(WDot(c, t, t));
  for (PetscInt k = 0; k <= c->m; k++) t[k] /= nrm;
  PetscFunctionReturn(0);
}

/* The end-to-end turn over the map at y = (x, log mu) (one adaptive evaluation), for a restart point whose file
   has no turn column */
PetscErrorCode ContMeasureTurn(Continuation c, const PetscReal y[], PetscReal *turn)
{
  PetscReal *fx;

  PetscFunctionBeginUser;
  PetscCall(PetscMalloc1(c->m, &fx));
  PetscCall(ContSetLambda(c, y[c->m]));
  PetscCall(StrobeApply(CurStrobe(c), y, fx));
  PetscCall(StrobeGetTurn(CurStrobe(c), turn));
  PetscCall(PetscFree(fx));
  c->lin_valid = PETSC_FALSE; /* the evaluation recorded steps of its own */
  PetscFunctionReturn(0);
}

/* Multipliers, curvature measures and the residual of the point y (the residual of the last corrector evaluation). */
PetscErrorCode ContEvaluate(Continuation c, const PetscReal y[], ContinuationPoint *pt)
{
  const PetscInt N = c->fil->N;
  PetscReal     *R, *kap, s2 = 0;
  PetscInt       n;

  PetscFunctionBeginUser;
  pt->branch   = c->label;
  pt->period   = c->br[c->cur].p;
  pt->mu       = PetscExpReal(y[c->m]);
  pt->residual = c->gx; /* of the corrector's last evaluation, at y */
  PetscCall(StrobeGetTurn(CurStrobe(c), &pt->turn)); /* the same evaluation's */
  PetscCall(StrobeGetLegs(CurStrobe(c), &pt->legs));
  PetscCall(FilamentGetStateSize(c->fil, &n));
  PetscCall(PetscMalloc2(n, &R, N - 2, &kap));
  PetscCall(StrobeToPositions(CurStrobe(c), y, R));
  PetscCall(FilamentCurvature(c->fil, R, kap));
  pt->kappa_max = 0;
  for (PetscInt i = 0; i < N - 2; i++) {
    s2 += kap[i] * kap[i];
    pt->kappa_max = PetscMax(pt->kappa_max, PetscAbsReal(kap[i]));
  }
  pt->kappa_rms = PetscSqrtReal(s2 / (N - 2));
  PetscCall(PetscFree2(R, kap));
  pt->nmult    = 0;
  pt->unstable = -1;
  if (c->stab_on) {
    const PetscReal *re, *im;
    PetscInt         k;
    PetscScalar     *a;
    Stability        st = c->br[c->cur].stab;
    PetscCall(ContSetLambda(c, y[c->m]));
    PetscCall(VecGetArrayWrite(c->Xm, &a));
    PetscCall(PetscArraycpy(a, y, c->m));
    PetscCall(VecRestoreArrayWrite(c->Xm, &a));
    PetscCall(StabilitySolve(st, c->Xm));
    PetscCall(StabilityGetMultipliers(st, &k, &re, &im, NULL));
    PetscCall(StabilityGetUnstableCount(st, &pt->unstable));
    pt->nmult = PetscMin(k, CONT_MAX_MULT);
    for (PetscInt i = 0; i < pt->nmult; i++) {
      pt->mult[2 * i]     = re[i];
      pt->mult[2 * i + 1] = im[i];
    }
    c->lin_valid = PETSC_FALSE; /* the stability solve recorded steps of its own */
  }
  PetscFunctionReturn(0);
}

/* The continuation's corrector: the bordered system G(y) = (F^p(x; e^lambda) - x, b.W (y - y_pred)) solved by a SNES
   on a matrix-free Jacobian, the unit tangent from the same bordered Jacobian, and the evaluation of a corrected point
   (curvature, multipliers). */
#include <private/continuationimpl.h>

/* The parameter of the current branch's map (and of every map on the shared filament) */
PetscErrorCode ContSetLambda(Continuation c, PetscReal lam)
{
  PetscFunctionBeginUser;
  PetscCall(StrobeSetMu(CurStrobe(c), PetscExpReal(lam)));
  PetscFunctionReturn(0);
}

/* Before the map at a trial point: far outside the requested range (a wild Newton step) it is never integrated (a
   domain error: the line search backs off); else lambda goes into the filament, and the map's evaluation replaces
   the record of the linearisation. A map that fails at a trial point (a wild Newton step: the N = 256 switch at
   5.507e5 tried a shape with a bond strain of 10) is a domain error too, in the Newton layer. */
static PetscErrorCode PrepareTrial(void *ctx, const PetscReal y[], PetscBool *ok)
{
  Continuation c = (Continuation)ctx;

  PetscFunctionBeginUser;
  *ok = (PetscBool)!(y[c->m] < PetscLogReal(c->mu_min) - 1 || y[c->m] > PetscLogReal(c->mu_max) + 1 ||
                     PetscIsInfOrNanReal(y[c->m]));
  if (!*ok) PetscFunctionReturn(0);
  PetscCall(ContSetLambda(c, y[c->m]));
  c->lin_valid = PETSC_FALSE;
  PetscFunctionReturn(0);
}

/* The border row of G(y): b.W (y - y_pred) */
static PetscErrorCode BorderResidual(void *ctx, const PetscReal y[], PetscReal g[], PetscReal *merit)
{
  Continuation c = (Continuation)ctx;

  PetscFunctionBeginUser;
  for (PetscInt k = 0; k <= c->m; k++) c->tmp[k] = y[k] - c->ypred[k];
  g[c->m] = WDot(c, c->border, c->tmp);
  c->glam = g[c->m];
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
  PetscCall(StrobeApplyFrozenAt(s, y, PetscExpReal(y[m] + c->fd_h), c->tmp));
  PetscCall(StrobeApplyFrozenAt(s, y, PetscExpReal(y[m] - c->fd_h), c->tmp2));
  for (PetscInt k = 0; k < m; k++) c->dfdlambda[k] = (c->tmp[k] - c->tmp2[k]) / (2 * c->fd_h);
  PetscCall(PetscArraycpy(c->ylin, y, m + 1));
  c->lin_valid = PETSC_TRUE;
  PetscFunctionReturn(0);
}

static PetscErrorCode Linearize(void *ctx, const PetscReal y[])
{
  PetscFunctionBeginUser;
  PetscCall(ContLinearize((Continuation)ctx, y));
  PetscFunctionReturn(0);
}

/* The border row of the products: [v; nu] -> b.W (v, nu) (the Newton layer forms D F^p v - v + dF/dlambda nu) */
static PetscErrorCode BorderProduct(void *ctx, const PetscReal v[], PetscReal y[])
{
  Continuation c = (Continuation)ctx;

  PetscFunctionBeginUser;
  y[c->m] = WDot(c, c->border, v);
  PetscFunctionReturn(0);
}

/* Converged on |F^p(x) - x| and |x| of the last evaluation, once the border equation holds */
static PetscErrorCode BorderedNorms(void *ctx, PetscInt it, PetscReal *xnorm, PetscReal *fnorm, PetscBool *test)
{
  Continuation c = (Continuation)ctx;

  PetscFunctionBeginUser;
  PetscCall(NewtonGetLastEvaluation(c->newton, NULL, NULL, xnorm, fnorm, NULL));
  *test = (PetscBool)(PetscAbsReal(c->glam) <= 1e-10);
  PetscFunctionReturn(0);
}

/* GMRES failed in a corrector or tangent solve: the products' step is refined for the rest of the branch
   (StrobeRefineDerivativeStep, which says why; -orbit_fd_h_min) and the solve is repeated; at the floor the failure
   stands. The point of the solve: the prediction (corrector) or the linearisation's (tangent). */
static PetscErrorCode ProductsRefined(void *ctx, PetscBool linear)
{
  Continuation    c   = (Continuation)ctx;
  const PetscReal lam = linear ? c->ylin[c->m] : c->ypred[c->m];
  PetscReal       h;

  PetscFunctionBeginUser;
  PetscCall(StrobeGetDerivativeStep(CurStrobe(c), &h));
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "  cont: GMRES failed in the %s solve at mu = %.6e; the products D F^p v are now central "
                        "differences at relative step %g on this branch (-orbit_fd_h_min), and the solve is repeated\n",
                        linear ? "tangent" : "corrector", (double)PetscExpReal(lam), (double)h));
  PetscFunctionReturn(0);
}

/* The corrector's Newton (SNES prefix -cont_) on the bordered system, with the hooks above */
PetscErrorCode ContCorrectorCreate(Continuation c)
{
  const NewtonOps ops = {.prepare   = PrepareTrial,  .residual = BorderResidual, .linearize = Linearize,
                         .product   = BorderProduct, .norms    = BorderedNorms,  .refined   = ProductsRefined};

  PetscFunctionBeginUser;
  PetscCall(NewtonCreate(CurStrobe(c), 1, &c->newton));
  PetscCall(NewtonSetOptionsPrefix(c->newton, "cont_"));
  PetscCall(NewtonSetOps(c->newton, &ops, c));
  PetscFunctionReturn(0);
}

/* The corrector's work arrays and vectors, and its Newton's set-up on the column dF/dlambda */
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
  PetscCall(NewtonSetParameterColumn(c->newton, c->dfdlambda));
  PetscCall(NewtonSetUp(c->newton));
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
  Newton              newton;
  SNES                snes;
  PetscInt            nfail;
  const char         *failure;

  PetscFunctionBeginUser;
  *its = 0;
  for (PetscInt k = 0; k <= c->m; k++) c->ypred[k] = y0[k] + s * d[k];
  PetscCall(PetscArraycpy(c->border, b, c->m + 1));
  PetscCall(VecGetArrayWrite(c->Y, &a));
  PetscCall(PetscArraycpy(a, c->ypred, c->m + 1));
  PetscCall(VecRestoreArrayWrite(c->Y, &a));
  *ok           = PETSC_FALSE;
  c->refusal[0] = 0;
  /* far outside the requested range: not worth a solve */
  if (c->ypred[c->m] < PetscLogReal(c->mu_min) - 1 || c->ypred[c->m] > PetscLogReal(c->mu_max) + 1) {
    PetscCall(PetscStrcpy(c->refusal, "the prediction is far outside -cont_mu_min/-cont_mu_max"));
    PetscFunctionReturn(0);
  }
  /* where GMRES fails the products' step is refined and the same step solved again from its prediction */
  PetscCall(ContGetNewton(c, &newton));
  PetscCall(NewtonSolve(newton, c->Y));
  PetscCall(NewtonGetSNES(newton, &snes));
  PetscCall(SNESGetConvergedReason(snes, &reason));
  PetscCall(SNESGetIterationNumber(snes, its)); /* of the last try */
  PetscCall(NewtonGetTrialFailures(newton, &nfail, &failure));
  *ok = (PetscBool)(reason > 0);
  if (!*ok && nfail)
    PetscCall(PetscSNPrintf(c->refusal, sizeof(c->refusal),
                            "the map failed at %" PetscInt_FMT " trial point(s), the last: %s", nfail, failure));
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
  Newton             newton;

  PetscFunctionBeginUser;
  PetscCall(ContLinearize(c, y));
  PetscCall(PetscArraycpy(c->border, b, c->m + 1));
  PetscCall(VecSet(c->E, 0));
  PetscCall(VecSetValue(c->E, c->m, 1, INSERT_VALUES));
  PetscCall(VecAssemblyBegin(c->E));
  PetscCall(VecAssemblyEnd(c->E));
  PetscCall(ContGetNewton(c, &newton));
  PetscCall(NewtonSolveLinear(newton, c->E, c->Z, PETSC_TRUE, &reason));
  *ok = (PetscBool)(reason > 0);
  if (!*ok) {
    SNES snes;
    PetscCall(NewtonGetSNES(newton, &snes));
    PetscCall(PetscInfo(snes, "tangent solve failed at mu = %g: %s\n", (double)PetscExpReal(y[c->m]),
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
  PetscInt   N, n;
  PetscReal *R, *kap, s2 = 0;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetBeads(c->fil, &N, NULL));
  pt->branch   = c->label;
  pt->period   = c->br[c->cur].p;
  pt->mu       = PetscExpReal(y[c->m]);
  PetscCall(NewtonGetLastEvaluation(c->newton, NULL, NULL, NULL, &pt->residual, NULL)); /* the corrector's, at y */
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

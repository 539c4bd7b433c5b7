/* Ensemble: one PETSc TS over nb independent filaments (include/ensemble.h). The state is (R_0, ..., R_{nb-1}, tau),
   one shared time entry, so the autonomous form and its step matrix are the Integrator's, block by block: the matrix
   shift I - J couples R_b only to R_b and tau, and tau's row is (0, ..., 0, shift), so it is solved as nb systems of
   order N dim + 1, each exactly the Integrator's (src/integrator.c, IntegratorStepMatrix). PETSc has no dense
   block-diagonal LU (PCBJACOBI would factor each block as a sparse AIJ matrix), hence the PCSHELL with one LAPACK or
   cuSOLVER LU per member and a MATSHELL that is only the KSP's handle on it. */
#include <ensemble.h>
#include <private/filamentimpl.h>
#include <private/integratorimpl.h>
#include <private/options.h>

struct _p_Ensemble {
  PetscInt               nb, n; /* members, filament state size; the TS state has nb n + 1 entries, tau last */
  Filament              *fil;   /* borrowed */
  TS ts, frozen;                /* adaptive; replays given step sizes (EnsembleIntegrateSteps, created on first use) */
  Vec                    X;
  Mat                    J;        /* MATSHELL: the blocks live in P (host) or in the members' device steps */
  PetscReal             *P, *w;    /* host blocks of order n + 1, LU-factored in place; w: two work vectors of n + 1 */
  PetscBLASInt          *piv;
  IntegratorCommon       cfg; /* the options shared with the Integrator */
  PetscBool              setup, is_explicit, jac_cuda, member_norm;
  PetscInt               worst;       /* member with the largest error in the last error estimate */
  PetscInt               bad;         /* member that stopped the last integration (-1: none) */
  PetscReal              bad_strain;  /* its bond strain when the strain guard stopped it */
  PetscReal              t0, t1;
  IntegratorStats        stats;
  PetscLogEvent          ev_rhs, ev_jac, ev_fac, ev_sol;
};

static PetscErrorCode RHSFunction(TS ts, PetscReal t, Vec X, Vec Y, void *ctx)
{
  Ensemble           e = (Ensemble)ctx;
  const PetscInt     m = e->nb * e->n;
  const PetscScalar *x;
  PetscScalar       *y;

  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(e->ev_rhs, 0, 0, 0, 0));
  PetscCall(VecGetArrayRead(X, &x));
  PetscCall(VecGetArrayWrite(Y, &y));
  PetscCall(FilamentVelocityEnsemble(e->nb, e->fil, x[m], x, y));
  y[m] = 1;
  PetscCall(VecRestoreArrayWrite(Y, &y));
  PetscCall(VecRestoreArrayRead(X, &x));
  e->stats.rhs++;
  PetscCall(PetscLogEventEnd(e->ev_rhs, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

static PetscErrorCode IFunction(TS ts, PetscReal t, Vec X, Vec Xdot, Vec F, void *ctx)
{
  PetscFunctionBeginUser;
  PetscCall(RHSFunction(ts, t, X, F, ctx));
  PetscCall(VecAYPX(F, -1.0, Xdot));
  PetscFunctionReturn(0);
}

/* Member b's block shift I - J_b, on the host or the device; the MATSHELL is assembled again so that its state
   changes and the KSP calls BlockLUSetUp (the factorizations) before the next solve. */
static PetscErrorCode IJacobian(TS ts, PetscReal t, Vec X, Vec Xdot, PetscReal shift, Mat A, Mat P, void *ctx)
{
  Ensemble           e = (Ensemble)ctx;
  const PetscInt     n = e->n, m = e->nb * n;
  const PetscScalar *x;

  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(e->ev_jac, 0, 0, 0, 0));
  PetscCall(VecGetArrayRead(X, &x));
  for (PetscInt b = 0; b < e->nb; b++) {
    if (e->jac_cuda) PetscCall(FilamentCUDAStepAssemble(e->fil[b], x[m], &x[b * n], shift));
    else {
      PetscCall(PetscArraycpy(e->w, &x[b * n], n));
      e->w[n] = x[m];
      PetscCall(IntegratorStepMatrix(e->fil[b], e->w, shift, -1, &e->P[b * (n + 1) * (n + 1)]));
    }
  }
  PetscCall(VecRestoreArrayRead(X, &x));
  PetscCall(MatAssemblyBegin(P, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(P, MAT_FINAL_ASSEMBLY));
  e->stats.jac++;
  PetscCall(PetscLogEventEnd(e->ev_jac, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

/* A zero pivot in any block is a PC failure: the Rosenbrock step is retried shorter, as with PETSc's own LU. */
static PetscErrorCode BlockLUSetUp(PC pc)
{
  Ensemble     e;
  PetscBLASInt k, info;
  PetscBool    singular = PETSC_FALSE;

  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &e));
  PetscCall(PetscBLASIntCast(e->n + 1, &k));
  PetscCall(PetscLogEventBegin(e->ev_fac, 0, 0, 0, 0));
  if (e->jac_cuda)
    for (PetscInt b = 0; b < e->nb; b++)
      PetscCall(FilamentCUDAStepFactorStart(e->fil[b])); /* all members' LUs at once */
  for (PetscInt b = 0; b < e->nb; b++) {
    PetscBool sing = PETSC_FALSE;
    if (e->jac_cuda) PetscCall(FilamentCUDAStepFactorFinish(e->fil[b], &sing));
    else {
      PetscCallBLAS("LAPACKgetrf",
                    LAPACKgetrf_(&k, &k, &e->P[b * (e->n + 1) * (e->n + 1)], &k, &e->piv[b * (e->n + 1)], &info));
      PetscCheck(info >= 0, PETSC_COMM_SELF, PETSC_ERR_LIB, "LAPACK getrf: argument %d is wrong", (int)-info);
      sing = info > 0 ? PETSC_TRUE : PETSC_FALSE;
    }
    singular = (PetscBool)(singular || sing);
  }
  PetscCall(PetscLogEventEnd(e->ev_fac, 0, 0, 0, 0));
  if (singular) PetscCall(PCSetFailedReason(pc, PC_FACTOR_NUMERIC_ZEROPIVOT));
  PetscFunctionReturn(0);
}

static PetscErrorCode BlockLUApply(PC pc, Vec bv, Vec xv)
{
  Ensemble           e;
  const PetscScalar *pb;
  PetscScalar       *px;
  PetscInt           n, m;
  PetscBLASInt       k, one = 1, info;

  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &e));
  n = e->n;
  m = e->nb * n;
  PetscCall(PetscBLASIntCast(n + 1, &k));
  PetscCall(PetscLogEventBegin(e->ev_sol, 0, 0, 0, 0));
  PetscCall(VecGetArrayRead(bv, &pb));
  PetscCall(VecGetArrayWrite(xv, &px));
  for (PetscInt b = 0; b < e->nb; b++) { /* on the device: every member's solve is started before any is waited for */
    PetscReal *w = e->w;
    PetscCall(PetscArraycpy(w, &pb[b * n], n));
    w[n] = pb[m];
    if (e->jac_cuda) PetscCall(FilamentCUDAStepSolveStart(e->fil[b], w));
    else {
      PetscCallBLAS("LAPACKgetrs",
                    LAPACKgetrs_("N", &k, &one, &e->P[b * (n + 1) * (n + 1)], &k, &e->piv[b * (n + 1)], w, &k, &info));
      PetscCheck(info == 0, PETSC_COMM_SELF, PETSC_ERR_LIB, "LAPACK getrs: argument %d is wrong", (int)-info);
      PetscCall(PetscArraycpy(&px[b * n], w, n));
      px[m] = w[n]; /* the same in every block: tau's row is (0, ..., 0, shift) */
    }
  }
  for (PetscInt b = 0; b < e->nb && e->jac_cuda; b++) {
    PetscReal *v = e->w + n + 1;
    PetscCall(FilamentCUDAStepSolveFinish(e->fil[b], v));
    PetscCall(PetscArraycpy(&px[b * n], v, n));
    px[m] = v[n];
  }
  PetscCall(VecRestoreArrayWrite(xv, &px));
  PetscCall(VecRestoreArrayRead(bv, &pb));
  PetscCall(PetscLogEventEnd(e->ev_sol, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

/* The step's error: the largest of the members' weighted norms, each over its own N dim entries and tau, with the
   weights of TSErrorWeightedNorm() (atol + rtol max(|u|, |y|)); rodas5p calls it through "TSErrorNorm_C". With the
   TS's norm over the whole state instead, one hard member's error would be averaged with the nb - 1 others. */
static PetscErrorCode MemberErrorNorm(TS ts, Vec U, Vec Y, NormType type, PetscReal *norm)
{
  Ensemble           e;
  const PetscScalar *u, *y;
  PetscReal          atol, rtol, worst = -1;
  PetscInt           n, m;

  PetscFunctionBeginUser;
  PetscCall(TSGetApplicationContext(ts, &e));
  PetscCall(TSGetTolerances(ts, &atol, NULL, &rtol, NULL));
  n = e->n;
  m = e->nb * n;
  PetscCall(VecGetArrayRead(U, &u));
  PetscCall(VecGetArrayRead(Y, &y));
  for (PetscInt b = 0; b < e->nb; b++) {
    PetscReal s = 0, eb;
    PetscInt  cnt = 0;
    for (PetscInt j = 0; j <= n; j++) {
      const PetscInt  i   = j < n ? b * n + j : m;
      const PetscReal err = PetscAbsScalar(y[i] - u[i]),
                      tol = atol + rtol * PetscMax(PetscAbsScalar(u[i]), PetscAbsScalar(y[i]));
      if (!(tol > 0)) continue;
      if (type == NORM_INFINITY) s = PetscMax(s, err / tol);
      else s += PetscSqr(err / tol);
      cnt++;
    }
    eb = type == NORM_INFINITY ? s : (cnt ? PetscSqrtReal(s / cnt) : 0);
    if (!(eb <= worst)) { /* also takes a NaN, so that it reaches the adaptor */
      worst    = eb;
      e->worst = b;
    }
  }
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscCall(VecRestoreArrayRead(U, &u));
  *norm = worst;
  PetscFunctionReturn(0);
}

/* Stops the TS on a non-finite state or (adaptive TS) a member over -integ_max_strain; Diagnose() says which member. */
static PetscErrorCode PostStep(TS ts)
{
  Ensemble           e;
  Vec                X;
  PetscReal          nrm;
  const PetscScalar *x;

  PetscFunctionBeginUser;
  PetscCall(TSGetApplicationContext(ts, &e));
  PetscCall(TSGetSolution(ts, &X));
  PetscCall(VecNorm(X, NORM_INFINITY, &nrm));
  PetscCall(VecGetArrayRead(X, &x));
  for (PetscInt b = 0; b < e->nb && e->bad < 0; b++) {
    PetscReal strain, rmax = 0;
    for (PetscInt i = 0; i < e->n; i++) rmax = PetscMax(rmax, PetscAbsReal(x[b * e->n + i]));
    if (PetscIsInfOrNanReal(nrm) && !PetscIsInfOrNanReal(rmax)) continue;
    if (PetscIsInfOrNanReal(rmax) || rmax > 1e8) {
      e->bad = b;
      PetscCall(TSSetConvergedReason(ts, TS_DIVERGED_NONLINEAR_SOLVE));
      break;
    }
    if (e->cfg.max_strain > 0 && ts == e->ts) { /* a frozen replay is not stopped by it, as in the Integrator */
      PetscCall(FilamentBondStrain(e->fil[b], &x[b * e->n], &strain));
      if (strain > e->cfg.max_strain) {
        e->bad        = b;
        e->bad_strain = strain;
        PetscCall(TSSetConvergedReason(ts, TS_DIVERGED_STEP_REJECTED));
      }
    }
  }
  PetscCall(VecRestoreArrayRead(X, &x));
  PetscFunctionReturn(0);
}

/* The Integrator's defaults and its -integ_ options on ts (IntegratorTSDefaults, IntegratorTSDefaultRosW) */
static PetscErrorCode ConfigureTS(Ensemble e, TS ts)
{
  PetscFunctionBeginUser;
  PetscCall(IntegratorTSDefaults(ts));
  PetscCall(TSSetApplicationContext(ts, e));
  if (ts == e->ts) PetscCall(TSSetMaxSNESFailures(ts, -1));
  PetscCall(TSSetPostStep(ts, PostStep));
  PetscCall(TSSetFromOptions(ts));
  PetscCall(IntegratorTSDefaultRosW(ts));
  PetscFunctionReturn(0);
}

/* Explicit types get the RHS form; implicit ones the implicit form and the block LU as the PC of their KSP, set after
   TSSetFromOptions() so that no -integ_pc_type can replace it. */
static PetscErrorCode AttachProblem(Ensemble e, TS ts)
{
  SNES snes;
  KSP  ksp;
  PC   pc;

  PetscFunctionBeginUser;
  if (e->is_explicit) {
    PetscCall(TSSetRHSFunction(ts, NULL, RHSFunction, e));
    PetscFunctionReturn(0);
  }
  PetscCall(TSSetIFunction(ts, NULL, IFunction, e));
  PetscCall(TSSetIJacobian(ts, e->J, e->J, IJacobian, e));
  PetscCall(TSGetSNES(ts, &snes));
  PetscCall(SNESGetKSP(snes, &ksp));
  PetscCall(KSPSetType(ksp, KSPPREONLY));
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PCSetType(pc, PCSHELL));
  PetscCall(PCShellSetContext(pc, e));
  PetscCall(PCShellSetName(pc, "block-diagonal dense LU, one block per member"));
  PetscCall(PCShellSetSetUp(pc, BlockLUSetUp));
  PetscCall(PCShellSetApply(pc, BlockLUApply));
  PetscFunctionReturn(0);
}

PetscErrorCode EnsembleCreate(PetscInt nb, const Filament fil[], Ensemble *ens)
{
  Ensemble e;

  PetscFunctionBeginUser;
  PetscCheck(nb >= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "An ensemble needs at least one member (got %" PetscInt_FMT ")", nb);
  PetscCall(IntegratorRegisterAll());
  PetscCall(PetscCalloc1(1, &e));
  e->nb         = nb;
  PetscCall(IntegratorCommonDefaults(&e->cfg));
  e->bad        = -1;
  PetscCall(PetscMalloc1(nb, &e->fil));
  for (PetscInt b = 0; b < nb; b++) e->fil[b] = fil[b];
  PetscCall(PetscLogEventRegister("EnsRHS", TS_CLASSID, &e->ev_rhs));
  PetscCall(PetscLogEventRegister("EnsJacobian", TS_CLASSID, &e->ev_jac));
  PetscCall(PetscLogEventRegister("EnsLUFactor", TS_CLASSID, &e->ev_fac));
  PetscCall(PetscLogEventRegister("EnsLUSolve", TS_CLASSID, &e->ev_sol));
  *ens = e;
  PetscFunctionReturn(0);
}

PetscErrorCode EnsembleSetFromOptions(Ensemble e)
{
  const PetscInt nb = e->nb;
  PetscInt       N, dim, m;
  PetscBool      ok;
  char           why[256];
  IntegratorFrame frame = INTEGRATOR_FRAME_AUTO;

  PetscFunctionBeginUser;
  PetscCall(FilamentEnsembleCompatible(nb, e->fil, &ok, why, sizeof(why)));
  PetscCheck(ok, PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
             "Ensemble: the members must share everything but mu (N, dim, flow, sigma, hydrodynamics, backend): %s",
             why);
  PetscCall(FilamentGetBeads(e->fil[0], &N, &dim));
  e->n = N * dim;
  m    = nb * e->n + 1;
  e->cfg.emulate = e->fil[0]->step_emulate; /* member 0's settings are the defaults */
  e->cfg.solver  = e->fil[0]->step_solver;
  PetscOptionsBegin(PETSC_COMM_SELF, "integ_", "Time integration of an ensemble of filaments", "Ensemble");
  PetscCall(OFOptionsCall(IntegratorCommonRead(PetscOptionsObject, &e->cfg))); /* its checks end the block */
  PetscCall(OFOptionsEnum("-frame", "Axes of the integration: an ensemble integrates in the lab's only (auto: lab)", "",
                          IntegratorFrames, (PetscEnum)frame, (PetscEnum *)&frame, NULL));
  PetscOptionsEnd();
  PetscCheck(frame != INTEGRATOR_FRAME_COROTATING, PETSC_COMM_SELF, PETSC_ERR_SUP,
             "-integ_frame corotating: an ensemble (-sweep_batch, -orbit_fd_batch) integrates in lab axes only, use "
             "-integ_frame lab or no batch");
  for (PetscInt b = 0; b < nb; b++) PetscCall(IntegratorCommonApply(&e->cfg, e->fil[b]));

  PetscCall(VecCreateSeq(PETSC_COMM_SELF, m, &e->X));
  PetscCall(MatCreateShell(PETSC_COMM_SELF, m, m, m, m, e, &e->J));
  PetscCall(TSCreate(PETSC_COMM_SELF, &e->ts));
  PetscCall(ConfigureTS(e, e->ts));
  {
    TSType type;
    PetscCall(TSGetType(e->ts, &type));
    PetscCall(PetscStrInList(type, "rk,euler,ssp,mprk", ',', &e->is_explicit));
    PetscCall(PetscStrcmp(type, "rodas5p", &e->member_norm));
  }
  if (!e->is_explicit) {
    FilamentMobilityType mt;
    PetscCall(FilamentGetMobilityType(e->fil[0], &mt));
    e->jac_cuda = (PetscBool)(e->cfg.jactype == INTEGRATOR_JACOBIAN_CUDA ||
                              (e->cfg.jactype == INTEGRATOR_JACOBIAN_AUTO && mt == FILAMENT_MOBILITY_CUDA));
    if (e->jac_cuda) {
      PetscBool have;
      PetscCall(FilamentCUDAAvailable(&have));
      PetscCheck(have || e->cfg.emulate, PETSC_COMM_SELF, PETSC_ERR_SUP,
                 "-integ_jacobian_type cuda: no CUDA device is visible to this process (or orbitfind was built without "
                 "CUDA); use -integ_jacobian_type cpu");
    } else
      PetscCall(
          PetscMalloc3((size_t)nb * (e->n + 1) * (e->n + 1), &e->P, nb * (e->n + 1), &e->piv, 2 * (e->n + 1), &e->w));
    if (!e->w) PetscCall(PetscMalloc1(2 * (e->n + 1), &e->w));
  }
  PetscCall(AttachProblem(e, e->ts));
  if (e->member_norm) PetscCall(PetscObjectComposeFunction((PetscObject)e->ts, "TSErrorNorm_C", MemberErrorNorm));
  {
    PetscReal rtol, atol;
    PetscCall(TSGetTolerances(e->ts, &atol, NULL, &rtol, NULL));
    PetscCheck(rtol >= 0 && atol >= 0 && rtol + atol > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
               "-integ_ts_rtol %g -integ_ts_atol %g: tolerances must be >= 0 and not both zero", (double)rtol,
               (double)atol);
  }
  e->setup = PETSC_TRUE;
  PetscFunctionReturn(0);
}

PetscErrorCode EnsembleGetDescription(Ensemble e, char *buf, size_t len)
{
  size_t k;

  PetscFunctionBeginUser;
  PetscCheck(e->setup, PETSC_COMM_SELF, PETSC_ERR_ORDER, "EnsembleSetFromOptions() has not been called");
  PetscCall(IntegratorTSDescription(e->ts, buf, len));
  PetscCall(PetscStrlen(buf, &k));
  PetscCall(PetscSNPrintf(buf + k, len - k, ", ensemble of %" PetscInt_FMT " (error %s)%s", e->nb,
                          e->member_norm ? "per member" : "over the whole ensemble",
                          e->jac_cuda ? (e->cfg.emulate ? ", step matrices and solves emulated on the host"
                                                        : ", step matrices and solves on the GPU")
                                      : ""));
  PetscFunctionReturn(0);
}

/* Why an integration stopped before t1, naming the member (its mu) that stopped it, or the one with the largest error
   estimate when the step size collapsed; the caller (orbitsweep) can then run that member alone. */
static PetscErrorCode Diagnose(Ensemble e, TS ts, TSConvergedReason reason)
{
  PetscReal t, dt, mu, sigma, K, da;
  PetscInt  steps;
  char      desc[256];
  const PetscInt b = e->bad >= 0 ? e->bad : e->worst;

  PetscFunctionBeginUser;
  PetscCall(TSGetTime(ts, &t));
  PetscCall(TSGetTimeStep(ts, &dt));
  PetscCall(TSGetStepNumber(ts, &steps));
  PetscCall(EnsembleGetDescription(e, desc, sizeof(desc)));
  PetscCall(FilamentGetParameters(e->fil[b], &mu, &sigma, &K, &da));
  if (e->bad >= 0 && e->bad_strain > 0)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED,
            "ensemble integration stopped at t = %g: member %" PetscInt_FMT
            " (mu %g) has a bond strain %.3g over -integ_max_strain %g (%s)",
            (double)t, b, (double)mu, (double)e->bad_strain, (double)e->cfg.max_strain, desc);
  if (e->bad >= 0)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED,
            "ensemble integration failed at t = %g after %" PetscInt_FMT " steps: the state of member %" PetscInt_FMT
            " (mu %g) became non-finite or blew up (positions beyond 1e8 L); nothing non-finite is written (%s)",
            (double)t, steps, b, (double)mu, desc);
  SETERRQ(PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED,
          "ensemble integration stopped at t = %g (step %g, %" PetscInt_FMT
          " steps) before the end time %g: %s; the largest error estimate was member %" PetscInt_FMT
          "'s (mu %g) (%s). Run that member alone for its own diagnosis, or loosen -integ_ts_rtol/-integ_ts_atol or "
          "raise -integ_ts_max_steps",
          (double)t, (double)dt, steps, (double)e->t1, TSConvergedReasons[reason], b, (double)mu, desc);
}

/* The stacked state (R0 of every member, then t0) into X, and the members' states out of it */
static PetscErrorCode LoadState(Ensemble e, PetscReal t0, PetscReal t1, const PetscReal R0[])
{
  const PetscInt m = e->nb * e->n;
  PetscScalar   *x;

  PetscFunctionBeginUser;
  PetscCall(VecGetArrayWrite(e->X, &x));
  PetscCall(PetscArraycpy(x, R0, m));
  x[m] = t0;
  PetscCall(VecRestoreArrayWrite(e->X, &x));
  e->bad        = -1;
  e->bad_strain = 0;
  e->worst      = 0;
  e->t0         = t0;
  e->t1         = t1;
  PetscFunctionReturn(0);
}

static PetscErrorCode StoreState(Ensemble e, PetscReal R1[])
{
  const PetscScalar *x;

  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(e->X, &x));
  PetscCall(PetscArraycpy(R1, x, e->nb * e->n));
  PetscCall(VecRestoreArrayRead(e->X, &x));
  PetscFunctionReturn(0);
}

PetscErrorCode EnsembleIntegrate(Ensemble e, PetscReal t0, PetscReal t1, const PetscReal R0[], PetscReal R1[])
{
  TSConvergedReason reason;
  PetscReal         tend;
  PetscInt          steps, rej, lits;

  PetscFunctionBeginUser;
  if (!e->setup) PetscCall(EnsembleSetFromOptions(e));
  PetscCall(LoadState(e, t0, t1, R0));
  PetscCall(TSSetTime(e->ts, t0));
  PetscCall(TSSetStepNumber(e->ts, 0));
  PetscCall(TSSetMaxTime(e->ts, t1));
  PetscCall(TSSetTimeStep(e->ts, PetscMin(e->cfg.dt0, t1 - t0)));
  PetscCall(TSSetSolution(e->ts, e->X));
  PetscCall(TSSolve(e->ts, e->X));
  PetscCall(TSGetConvergedReason(e->ts, &reason));
  PetscCall(TSGetTime(e->ts, &tend));
  PetscCall(TSGetStepNumber(e->ts, &steps));
  PetscCall(TSGetStepRejections(e->ts, &rej)); /* TSSolve() from step 0 resets these counters */
  PetscCall(TSGetKSPIterations(e->ts, &lits));
  e->stats.steps += steps;
  e->stats.rejects += rej;
  e->stats.solves += lits;
  e->stats.runs++;
  if (reason < 0 || e->bad >= 0 || tend < t1 - 1e-12 * PetscMax(1, PetscAbsReal(t1)))
    PetscCall(Diagnose(e, e->ts, reason));
  PetscCall(StoreState(e, R1));
  PetscFunctionReturn(0);
}

/* Replays the step sizes h[0 .. nsteps-1] from t0 (a record of the Integrator, IntegratorGetRecord) on a second TS with
   TSADAPTNONE: the frozen map of every member at once, e.g. the two sides of a central difference. On the CPU each
   member's result is bitwise that of IntegratorIntegrateFrozen() from its start (the same operations per member). */
PetscErrorCode EnsembleIntegrateSteps(Ensemble e, PetscReal t0, PetscReal t1, PetscInt nsteps, const PetscReal h[],
                                      const PetscReal R0[], PetscReal R1[])
{
  TSConvergedReason reason;
  PetscInt          lits;

  PetscFunctionBeginUser;
  if (!e->setup) PetscCall(EnsembleSetFromOptions(e));
  if (!e->frozen) {
    TSAdapt adapt;
    PetscCall(TSCreate(PETSC_COMM_SELF, &e->frozen));
    PetscCall(ConfigureTS(e, e->frozen));
    PetscCall(AttachProblem(e, e->frozen));
    PetscCall(TSGetAdapt(e->frozen, &adapt));
    PetscCall(TSAdaptSetType(adapt, TSADAPTNONE));
  }
  PetscCall(LoadState(e, t0, t1, R0));
  PetscCall(TSSetTime(e->frozen, t0));
  PetscCall(TSSetStepNumber(e->frozen, 0));
  PetscCall(TSSetMaxTime(e->frozen, t1));
  PetscCall(TSSetSolution(e->frozen, e->X));
  PetscCall(TSSetUp(e->frozen));
  PetscCall(TSGetKSPIterations(e->frozen, &lits));
  for (PetscInt k = 0; k < nsteps; k++) {
    PetscCall(TSSetTimeStep(e->frozen, h[k]));
    PetscCall(TSStep(e->frozen));
    PetscCall(TSGetConvergedReason(e->frozen, &reason));
    if (reason < 0 || e->bad >= 0) PetscCall(Diagnose(e, e->frozen, reason));
  }
  {
    PetscInt lits1;
    PetscCall(TSGetKSPIterations(e->frozen, &lits1));
    e->stats.solves += lits1 - lits;
  }
  e->stats.steps += nsteps;
  e->stats.runs++;
  PetscCall(StoreState(e, R1));
  PetscFunctionReturn(0);
}

PetscErrorCode EnsembleGetStats(Ensemble e, IntegratorStats *s)
{
  PetscFunctionBeginUser;
  *s = e->stats;
  PetscFunctionReturn(0);
}

PetscErrorCode EnsembleDestroy(Ensemble *ens)
{
  Ensemble e = *ens;

  PetscFunctionBeginUser;
  if (!e) PetscFunctionReturn(0);
  PetscCall(TSDestroy(&e->ts));
  PetscCall(TSDestroy(&e->frozen));
  PetscCall(VecDestroy(&e->X));
  PetscCall(MatDestroy(&e->J));
  if (e->P) PetscCall(PetscFree3(e->P, e->piv, e->w));
  else PetscCall(PetscFree(e->w));
  PetscCall(PetscFree(e->fil));
  PetscCall(PetscFree(e));
  *ens = NULL;
  PetscFunctionReturn(0);
}

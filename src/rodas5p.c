/* TS type "rodas5p": Rodas5P (Steinbrecher 2022), an 8-stage stiffly accurate L-stable Rosenbrock method of
   order 5 with an embedded solution of order 4; coefficients as in OrdinaryDiffEq.jl's Rodas5PTableau.
   Written by hand because PETSc 3.18's TSROSW takes at most 7 stages (TSRosWRegister() inverts Gamma with
   fixed-size kernels). It works in the transformed variables of Hairer & Wanner (IV.7.25) on the implicit form
   F(t, X, Xdot) = Xdot - V(X) that the integrator gives to every implicit type:
     (I/(h gamma) - dV/dX(X_0)) u_i = V(Y_i) + sum_{j<i} (C_ij / h) u_j,   Y_i = X_0 + sum_{j<i} a_ij u_j,
     X_1 = X_0 + sum_j m_j u_j,   embedded X_1 - u_8 (stiff accuracy: the two weight vectors differ in the last entry).
   One Jacobian and one factorisation per step, through the TS's IJacobian and the KSP of its SNES (so the
   -integ_ksp_ and -integ_pc_ options apply; the integrator sets a dense LU). The step-size control is the TS's
   TSAdapt, as for TSROSW. No dF/dt term: the integrator makes the filament ODE autonomous (time is a state).
   An application may run a step's stage sequence itself ("TSRodas5PSetStages_C", below: the device step's). */
#include <petsc/private/tsimpl.h>
#include <private/integratorimpl.h>

#define RODAS5P_STAGES 8

typedef struct {
  PetscReal a[RODAS5P_STAGES][RODAS5P_STAGES], C[RODAS5P_STAGES][RODAS5P_STAGES], m[RODAS5P_STAGES], me[RODAS5P_STAGES],
      c[RODAS5P_STAGES];
  PetscReal    gamma;
  PetscReal    h_taken;          /* size of the last accepted step, exactly as used in its stages */
  Vec         *U;                /* stage increments u_i */
  Vec         *F;                /* stage IFunction values -V(Y_i) */
  Vec          Y, Rhs, Zero;     /* stage argument, linear right-hand side, Xdot = 0 */
  Vec          Xprev;            /* state at the start of the step (rollback) */
  TSStepStatus status;
  TSRodas5PStagesFn stages;      /* the application's stage sequence, or NULL */
  void             *stages_ctx;
} TS_Rodas5P;

/* The published transformed coefficients; rows 7 and 8 of a, and m and the embedded weights, follow from stiff
   accuracy (stage 7 argument = stage 6 argument + u_6, stage 8 = stage 7 + u_7). r is zeroed (PetscNew). */
static void Rodas5PTableau(TS_Rodas5P *r)
{
  static const PetscReal a6[6][5] = {
    {0,                  0,                   0,                   0,                    0                   },
    {3.0,                0,                   0,                   0,                    0                   },
    {2.849394379747939,  0.45842242204463923, 0,                   0,                    0                   },
    {-6.954028509809101, 2.489845061869568,   -10.358996098473584, 0,                    0                   },
    {2.8029986275628964, 0.5072464736228206,  -0.3988312541770524, -0.04721187230404641, 0                   },
    {-7.502846399306121, 2.561846144803919,   -11.627539656261098, -0.18268767659942256, 0.030198172008377946}
  };
  static const PetscReal C[RODAS5P_STAGES][RODAS5P_STAGES - 1] = {
      {0},
      {-14.155112264123755},
      {-17.97296035885952, -2.859693295451294},
      {147.12150275711716, -1.41221402718213, 71.68940251302358},
      {165.43517024871676, -0.4592823456491126, 42.90938336958603, -5.961986721573306},
      {24.854864614690072, -3.0009227002832186, 47.4931110020768, 5.5814197821558125, -0.6610691825249471},
      {30.91273214028599, -3.1208243349937974, 77.79954646070892, 34.28646028294783, -19.097331116725623,
       -28.087943162872662},
      {37.80277123390563, -3.2571969029072276, 112.26918849496327, 66.9347231244047, -40.06618937091002,
       -54.66780262877968, -9.48861652309627}};
  static const PetscReal c[RODAS5P_STAGES] = {
      0, 0.6358126895828704, 0.4095798393397535, 0.9769306725060716, 0.4288403609558664, 1, 1, 1};

  r->gamma = 0.21193756319429014;
  for (PetscInt i = 0; i < RODAS5P_STAGES; i++) {
    for (PetscInt j = 0; j < 5; j++) r->a[i][j] = a6[PetscMin(i, 5)][j];
    for (PetscInt j = 5; j < i; j++) r->a[i][j] = 1;
    for (PetscInt j = 0; j < i; j++) r->C[i][j] = C[i][j];
    r->c[i] = c[i];
  }
  for (PetscInt j = 0; j < RODAS5P_STAGES; j++) {
    r->m[j]  = j < 5 ? a6[5][j] : 1;
    r->me[j] = j < RODAS5P_STAGES - 1 ? r->m[j] : 0;
  }
}

/* X = X_0 + sum_j w_j u_j over the completed stages, with X_0 the state at the start of the step */
static PetscErrorCode Combine(TS_Rodas5P *r, const PetscReal w[], PetscInt k, Vec X)
{
  PetscScalar ws[RODAS5P_STAGES];

  PetscFunctionBegin;
  for (PetscInt j = 0; j < k; j++) ws[j] = w[j];
  PetscCall(VecCopy(r->Xprev, X));
  if (k) PetscCall(VecMAXPY(X, k, ws, r->U));
  PetscFunctionReturn(0);
}

static PetscErrorCode TSStep_Rodas5P(TS ts)
{
  TS_Rodas5P *r = (TS_Rodas5P *)ts->data;
  const PetscInt s = RODAS5P_STAGES;
  SNES        snes;
  KSP         ksp;
  Mat         A, P;
  TSAdapt     adapt;
  PetscInt    rejections = 0;
  PetscBool   accept     = PETSC_TRUE, stageok, resident;
  PetscReal   next_h     = ts->time_step;

  PetscFunctionBegin;
  if (!ts->steprollback) PetscCall(VecCopy(ts->vec_sol, r->Xprev));
  /* the application's stages skip TSPreStage, TSPostStage and TSAdaptCheckStage: only without hooks for them */
  resident = (PetscBool)(r->stages && !ts->prestage && !ts->poststage && !ts->functiondomainerror);
  PetscCall(TSGetSNES(ts, &snes));
  PetscCall(SNESGetKSP(snes, &ksp));
  PetscCall(TSGetIJacobian(ts, &A, &P, NULL, NULL));
  PetscCall(TSGetAdapt(ts, &adapt));
  r->status = TS_STEP_INCOMPLETE;
  while (!ts->reason && r->status != TS_STEP_COMPLETE) {
    const PetscReal h = ts->time_step;
    PetscCall(TSComputeIJacobian(ts, ts->ptime, r->Xprev, r->Zero, 1 / (h * r->gamma), A, P, PETSC_FALSE));
    PetscCall(KSPSetOperators(ksp, A, P));
    if (resident) {
      PetscBool done, failed;
      PetscCall(r->stages(ts, h, r->Xprev, ts->vec_sol, r->U[s - 1], &done, &failed, r->stages_ctx));
      if (failed) { /* the step's matrix has no usable factorization: as a failed linear solve below */
        ts->num_snes_failures++;
        if (ts->max_snes_failures > 0 && ts->num_snes_failures >= ts->max_snes_failures)
          ts->reason = TS_DIVERGED_NONLINEAR_SOLVE;
        ts->time_step = h / 4;
        goto reject_step;
      }
      if (done) {
        ts->ksp_its += s;
        goto stages_done;
      }
    }
    for (PetscInt i = 0; i < s; i++) {
      const PetscReal    ti = ts->ptime + r->c[i] * h;
      PetscScalar        w[RODAS5P_STAGES];
      KSPConvergedReason kreason;
      PetscInt           its;

      PetscCall(TSPreStage(ts, ti));
      PetscCall(Combine(r, r->a[i], i, r->Y));
      PetscCall(TSAdaptCheckStage(adapt, ts, ti, r->Y, &stageok));
      if (!stageok) { /* outside the function's domain: retry shorter (TSROSW would retry the same step) */
        ts->time_step = h / 4;
        goto reject_step;
      }
      PetscCall(TSComputeIFunction(ts, ti, r->Y, r->Zero, r->F[i], PETSC_FALSE)); /* F = -V(Y_i) */
      for (PetscInt j = 0; j < i; j++) w[j] = r->C[i][j] / h;
      PetscCall(VecAXPBY(r->Rhs, -1, 0, r->F[i]));
      if (i) PetscCall(VecMAXPY(r->Rhs, i, w, r->U));
      PetscCall(KSPSolve(ksp, r->Rhs, r->U[i]));
      PetscCall(KSPGetIterationNumber(ksp, &its));
      PetscCall(KSPGetConvergedReason(ksp, &kreason));
      ts->ksp_its += PetscMax(its, 1);
      if (kreason < 0) { /* a failed linear solve counts as a nonlinear-solve failure, as in the other implicit types */
        ts->num_snes_failures++;
        if (ts->max_snes_failures > 0 && ts->num_snes_failures >= ts->max_snes_failures) {
          ts->reason = TS_DIVERGED_NONLINEAR_SOLVE;
          PetscCall(PetscInfo(ts, "Step=%" PetscInt_FMT ", linear solve failed (%s), %" PetscInt_FMT " failures\n",
                              ts->steps, KSPConvergedReasons[kreason], ts->num_snes_failures));
        }
        ts->time_step = h / 4;
        goto reject_step;
      }
      PetscCall(TSPostStage(ts, ti, i, r->U));
    }
    PetscCall(Combine(r, r->m, s, ts->vec_sol));
  stages_done:
    r->status = TS_STEP_PENDING;
    PetscCall(TSAdaptCandidatesClear(adapt));
    PetscCall(TSAdaptCandidateAdd(adapt, "rodas5p", 5, 1, 1.0, (PetscReal)s, PETSC_TRUE));
    PetscCall(TSAdaptChoose(adapt, ts, h, NULL, &next_h, &accept));
    r->status = accept ? TS_STEP_COMPLETE : TS_STEP_INCOMPLETE;
    if (!accept) {
      PetscCall(VecCopy(r->Xprev, ts->vec_sol));
      ts->time_step = next_h;
      goto reject_step;
    }
    r->h_taken = h;
    ts->ptime += ts->time_step;
    ts->time_step = next_h;
    break;

  reject_step:
    ts->reject++;
    accept = PETSC_FALSE;
    if (!ts->reason && ++rejections > ts->max_reject && ts->max_reject >= 0) {
      ts->reason = TS_DIVERGED_STEP_REJECTED;
      PetscCall(PetscInfo(ts,
                          "Step=%" PetscInt_FMT ", step rejections %" PetscInt_FMT
                          " greater than current TS allowed, stopping solve\n",
                          ts->steps, rejections));
    }
  }
  PetscFunctionReturn(0);
}

/* The solution of order 5 or the embedded one of order 4 (the adaptor's error estimate compares them). */
static PetscErrorCode TSEvaluateStep_Rodas5P(TS ts, PetscInt order, Vec X, PetscBool *done)
{
  TS_Rodas5P *r = (TS_Rodas5P *)ts->data;

  PetscFunctionBegin;
  if (order == 5 || order == 4) { /* before completion from X_0, after it from the completed solution */
    if (r->status == TS_STEP_INCOMPLETE) PetscCall(Combine(r, order == 5 ? r->m : r->me, RODAS5P_STAGES, X));
    else {
      PetscCall(VecCopy(ts->vec_sol, X));
      if (order == 4)
        PetscCall(VecAXPY(X, -1, r->U[RODAS5P_STAGES - 1])); /* the weights differ in the last stage only */
    }
    if (done) *done = PETSC_TRUE;
  } else {
    PetscCheck(done, PetscObjectComm((PetscObject)ts), PETSC_ERR_SUP,
               "rodas5p evaluates its step at order 5 or 4, not %" PetscInt_FMT, order);
    *done = PETSC_FALSE;
  }
  PetscFunctionReturn(0);
}

/* The adaptor's error estimate: the norm of the difference of the two solutions, by TSErrorWeightedNorm() as
   TSADAPTBASIC computes it without this hook, unless the application composed "TSErrorNorm_C" on the TS (the
   Ensemble does: a batch of independent systems is held to the tolerance member by member, not on average). */
static PetscErrorCode TSEvaluateWLTE_Rodas5P(TS ts, NormType wnormtype, PetscInt *order, PetscReal *wlte)
{
  TS_Rodas5P *r = (TS_Rodas5P *)ts->data;
  PetscErrorCode (*norm)(TS, Vec, Vec, NormType, PetscReal *) = NULL;
  PetscReal enorma, enormr;

  PetscFunctionBegin;
  PetscCall(TSEvaluateStep_Rodas5P(ts, 4, r->Y, NULL)); /* Y, the stage argument, is free once the stages are done */
  PetscCall(PetscObjectQueryFunction((PetscObject)ts, "TSErrorNorm_C", &norm));
  if (norm) PetscCall(norm(ts, ts->vec_sol, r->Y, wnormtype, wlte));
  else PetscCall(TSErrorWeightedNorm(ts, ts->vec_sol, r->Y, wnormtype, wlte, &enorma, &enormr));
  *order = 5;
  PetscFunctionReturn(0);
}

static PetscErrorCode TSRollBack_Rodas5P(TS ts)
{
  TS_Rodas5P *r = (TS_Rodas5P *)ts->data;

  PetscFunctionBegin;
  PetscCall(VecCopy(r->Xprev, ts->vec_sol));
  PetscFunctionReturn(0);
}

static PetscErrorCode TSSetUp_Rodas5P(TS ts)
{
  TS_Rodas5P *r = (TS_Rodas5P *)ts->data;

  PetscFunctionBegin;
  if (!r->U) PetscCall(VecDuplicateVecs(ts->vec_sol, RODAS5P_STAGES, &r->U));
  if (!r->Y) PetscCall(VecDuplicate(ts->vec_sol, &r->Y));
  if (!r->F) PetscCall(VecDuplicateVecs(ts->vec_sol, RODAS5P_STAGES, &r->F));
  if (!r->Rhs) PetscCall(VecDuplicate(ts->vec_sol, &r->Rhs));
  if (!r->Xprev) PetscCall(VecDuplicate(ts->vec_sol, &r->Xprev));
  if (!r->Zero) {
    PetscCall(VecDuplicate(ts->vec_sol, &r->Zero));
    PetscCall(VecZeroEntries(r->Zero));
  }
  PetscFunctionReturn(0);
}

static PetscErrorCode TSReset_Rodas5P(TS ts)
{
  TS_Rodas5P *r = (TS_Rodas5P *)ts->data;

  PetscFunctionBegin;
  if (r->U) PetscCall(VecDestroyVecs(RODAS5P_STAGES, &r->U));
  PetscCall(VecDestroy(&r->Y));
  if (r->F) PetscCall(VecDestroyVecs(RODAS5P_STAGES, &r->F));
  PetscCall(VecDestroy(&r->Rhs));
  PetscCall(VecDestroy(&r->Xprev));
  PetscCall(VecDestroy(&r->Zero));
  PetscFunctionReturn(0);
}

/* The step just accepted, exactly as its stages used it; ptime - ptime_prev can differ from it by rounding, so
   the integrator records this one when the TS type offers it (then a replay of the recorded steps is bitwise). */
static PetscErrorCode TSGetStepTaken_Rodas5P(TS ts, PetscReal *h)
{
  PetscFunctionBegin;
  *h = ((TS_Rodas5P *)ts->data)->h_taken;
  PetscFunctionReturn(0);
}

/* What the step just accepted leaves for its tangent (src/tangent.c, captured while the map runs): its start X_0,
   the stage increments u_i and the stage values F_i = -V(Y_i). Valid until the next step. */
static PetscErrorCode TSRodas5PGetStages_Rodas5P(TS ts, Vec *X0, const Vec **U, const Vec **F)
{
  TS_Rodas5P *r = (TS_Rodas5P *)ts->data;

  PetscFunctionBegin;
  *X0 = r->Xprev;
  *U  = r->U;
  *F  = r->F;
  PetscFunctionReturn(0);
}

/* fn runs the stages of every step from here on (NULL: the TS's own loop). fn(ts, h, X0, X, ulast, &done, &failed,
   ctx) comes after the step's IJacobian at X0 with shift 1/(h gamma): done, X = X0 + sum m_j u_j and ulast = u_8
   (the error estimate's, as the weights of the two solutions differ in the last stage only); failed, the step's
   matrix is singular (retried shorter, as a failed linear solve); neither, the TS's own loop runs the step. The
   stage vectors other than u_8 are then not the step's: TSRodas5PGetStages_C is for steps of the TS's own loop. */
static PetscErrorCode TSRodas5PSetStages_Rodas5P(TS ts, TSRodas5PStagesFn fn, void *ctx)
{
  TS_Rodas5P *r = (TS_Rodas5P *)ts->data;

  PetscFunctionBegin;
  r->stages     = fn;
  r->stages_ctx = ctx;
  PetscFunctionReturn(0);
}

static PetscErrorCode TSDestroy_Rodas5P(TS ts)
{
  PetscFunctionBegin;
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, "TSRodas5PSetStages_C", NULL));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, "TSGetStepTaken_C", NULL));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, "TSRodas5PGetStages_C", NULL));
  PetscCall(TSReset_Rodas5P(ts));
  PetscCall(PetscFree(ts->data));
  PetscFunctionReturn(0);
}

static PetscErrorCode TSView_Rodas5P(TS ts, PetscViewer viewer)
{
  PetscBool iascii;

  PetscFunctionBegin;
  PetscCall(PetscObjectTypeCompare((PetscObject)viewer, PETSCVIEWERASCII, &iascii));
  if (iascii)
    PetscCall(PetscViewerASCIIPrintf(
        viewer, "  Rodas5P: 8-stage stiffly accurate L-stable Rosenbrock, order 5, embedded order 4\n"));
  PetscFunctionReturn(0);
}

static PetscErrorCode TSCreate_Rodas5P(TS ts)
{
  TS_Rodas5P *r;

  PetscFunctionBegin;
  PetscCall(PetscNew(&r));
  Rodas5PTableau(r);
  ts->data                = r;
  ts->ops->step           = TSStep_Rodas5P;
  ts->ops->evaluatestep   = TSEvaluateStep_Rodas5P;
  ts->ops->evaluatewlte   = TSEvaluateWLTE_Rodas5P;
  ts->ops->rollback       = TSRollBack_Rodas5P;
  ts->ops->setup          = TSSetUp_Rodas5P;
  ts->ops->reset          = TSReset_Rodas5P;
  ts->ops->destroy        = TSDestroy_Rodas5P;
  ts->ops->view           = TSView_Rodas5P;
  ts->usessnes            = PETSC_TRUE;
  ts->default_adapt_type  = TSADAPTBASIC;
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, "TSGetStepTaken_C", TSGetStepTaken_Rodas5P));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, "TSRodas5PGetStages_C", TSRodas5PGetStages_Rodas5P));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, "TSRodas5PSetStages_C", TSRodas5PSetStages_Rodas5P));
  PetscFunctionReturn(0);
}

/* The tableau for the tangent of a step sequence (src/tangent.c), which replays the stages outside the TS */
PetscErrorCode IntegratorRodas5PTableau(PetscInt *stages, PetscReal *gamma, PetscReal a[], PetscReal C[], PetscReal m[])
{
  TS_Rodas5P r;

  PetscFunctionBeginUser;
  PetscCall(PetscMemzero(&r, sizeof(r)));
  Rodas5PTableau(&r);
  *stages = RODAS5P_STAGES;
  *gamma  = r.gamma;
  for (PetscInt i = 0; i < RODAS5P_STAGES; i++) {
    for (PetscInt j = 0; j < RODAS5P_STAGES; j++)
      a[i * RODAS5P_STAGES + j] = r.a[i][j], C[i * RODAS5P_STAGES + j] = r.C[i][j];
    m[i] = r.m[i];
  }
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorRegisterRodas5P(void)
{
  PetscFunctionBegin;
  PetscCall(TSRegister("rodas5p", TSCreate_Rodas5P));
  PetscFunctionReturn(0);
}

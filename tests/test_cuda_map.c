/* -test_emulate (no GPU needed): the device step's path run on the host (its kernels' code, BLAS and LAPACK;
   -integ_jacobian_emulate) with its two solvers, LU and inverse, the inverse both stage by stage and with the
   resident stages (-integ_step_resident), against the CPU path, for one period and for the frozen replay of its steps
   (the second TS, which shares the step matrix), to 1e-8 at N = 32; this checks the integrator's PCSHELL, its
   refactoring after every IJacobian, the sharing, the inverse solver's logic (its Newton-Schulz updates must serve
   most steps, no solve may fall back to the LU; the solves' backward errors are checked against PETSc's LU in
   test_cuda) and the resident stages' (they must run at least 3/4 of the steps), everything of the device step but
   the device.
   Without -test_emulate, a whole one-period map on the GPU against the CPU: the same integrator from the same start
   (1) all on the CPU, (2) with the velocity from the CUDA kernel (-mobility_type cuda) and the step's Jacobian and LU
   on the host (-integ_jacobian_type cpu), (3) with the velocity, Jacobian and the solves on the device
   (-integ_jacobian_type cuda) by cuSOLVER's LU, (4) the same by the inverse solver stage by stage, (5) by the inverse
   solver with the resident stages launched kernel by kernel (-integ_step_graph 0), (6) the same as one CUDA graph a
   step; the end states of (2)-(6) must agree with (1) to the map's accuracy at this tolerance (1e-7), (4)-(6) obey the
   solver checks above, and (6) must have run its graphs. Exits 77 (skipped) without a CUDA device. */
#include <private/filamentimpl.h>
#include <integrator.h>

/* the inverse solver's checks, and with resident stages theirs; prints what the solver did */
static PetscErrorCode CheckSolver(Filament f, const char *name, PetscBool inverse, PetscBool resident, PetscBool graph,
                                  PetscBool *ok)
{
  FilamentStepStats st;

  PetscFunctionBeginUser;
  PetscCall(FilamentCUDAStepGetStats(f, &st));
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "  %s: %" PetscInt64_FMT " factors (%" PetscInt64_FMT " from an LU, %" PetscInt64_FMT
                        " spared by E^2, %" PetscInt64_FMT " Newton-Schulz updates), %" PetscInt64_FMT
                        " solves, %.2f corrections a solve, %" PetscInt64_FMT " late, %" PetscInt64_FMT
                        " by the LU; %" PetscInt64_FMT " resident steps (%" PetscInt64_FMT " handed back); "
                        "max ||I - P X||_F %.2e, max backward error %.2e\n",
                        name, st.factors, st.fresh, st.rescued, st.updates, st.solves,
                        st.solves ? (double)st.corrections / (double)st.solves : 0.0, st.late, st.fallbacks, st.steps,
                        st.redone, (double)st.emax, (double)st.bemax));
  *ok = PETSC_TRUE;
  if (inverse)
    *ok = (PetscBool)(st.factors > 0 && st.updates >= st.factors / 2 && st.fallbacks == 0);
  if (!*ok)
    PetscCall(PetscPrintf(
        PETSC_COMM_SELF,
        "FAIL %s: the inverse solver must update at least half its factors and fall back on no solve\n", name));
  if (resident && !(4 * (st.steps - st.redone) >= 3 * st.factors)) {
    *ok = PETSC_FALSE;
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "FAIL %s: the resident stages must run at least 3/4 of the steps\n", name));
  }
  if (!resident && st.steps) {
    *ok = PETSC_FALSE;
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "FAIL %s: -integ_step_resident 0 ran resident stages\n", name));
  }
  if (graph && (!st.graphs || st.graph_error)) {
    *ok = PETSC_FALSE;
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "FAIL %s: %" PetscInt64_FMT " graphs captured, capture error %d\n", name,
                          st.graphs, (int)st.graph_error));
  }
  if (!graph && st.graphs) {
    *ok = PETSC_FALSE;
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "FAIL %s: -integ_step_graph 0 captured graphs\n", name));
  }
  PetscFunctionReturn(0);
}

static PetscErrorCode Emulated(PetscInt N, PetscReal tol, PetscBool *pass)
{
  const char *name[4] = {"cpu", "emulated device step, LU", "emulated device step, inverse",
                         "emulated device step, inverse, resident stages"};
  Filament    f[4];
  Integrator  in[4];
  PetscInt    n;
  PetscReal  *R0, *R1[4], *Rf[4], T, d[4] = {0, 0, 0, 0}, df[4] = {0, 0, 0, 0};

  PetscFunctionBeginUser;
  *pass = PETSC_TRUE;
  for (PetscInt k = 0; k < 4; k++) {
    IntegratorStats st;
    PetscCall(FilamentCreate(PETSC_COMM_SELF, &f[k]));
    PetscCall(FilamentSetBeads(f[k], N, 2));
    PetscCall(FilamentSetUp(f[k]));
    PetscCall(IntegratorCreate(f[k], &in[k]));
    PetscCall(IntegratorSetFrame(
        in[k], INTEGRATOR_FRAME_LAB)); /* the device paths integrate in lab axes: compare like with like */
    if (k) {
      PetscCall(PetscOptionsSetValue(NULL, "-integ_jacobian_type", "cuda"));
      PetscCall(PetscOptionsSetValue(NULL, "-integ_jacobian_emulate", "1"));
      PetscCall(PetscOptionsSetValue(NULL, "-integ_step_solver", k == 1 ? "lu" : "inverse"));
      PetscCall(PetscOptionsSetValue(NULL, "-integ_step_resident", k == 3 ? "1" : "0"));
    }
    PetscCall(IntegratorSetFromOptions(in[k]));
    PetscCall(PetscOptionsClearValue(NULL, "-integ_jacobian_type"));
    PetscCall(PetscOptionsClearValue(NULL, "-integ_jacobian_emulate"));
    PetscCall(PetscOptionsClearValue(NULL, "-integ_step_solver"));
    PetscCall(PetscOptionsClearValue(NULL, "-integ_step_resident"));
    PetscCall(FilamentGetStateSize(f[k], &n));
    if (!k) {
      PetscCall(PetscMalloc5(n, &R0, n, &R1[0], n, &R1[1], n, &R1[2], n, &R1[3]));
      PetscCall(PetscMalloc4(n, &Rf[0], n, &Rf[1], n, &Rf[2], n, &Rf[3]));
    }
    PetscCall(FilamentInitialState(f[k], R0));
    PetscCall(FilamentGetPeriod(f[k], &T));
    PetscCall(IntegratorIntegrate(in[k], 0, T, R0, R1[k]));
    PetscCall(IntegratorIntegrateFrozen(in[k], R0, Rf[k])); /* the second TS, on the same recorded steps */
    PetscCall(IntegratorGetStats(in[k], &st));
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "N = %" PetscInt_FMT " %s: %" PetscInt_FMT " steps, %" PetscInt_FMT
                          " Jacobians, %" PetscInt_FMT " linear solves\n",
                          N, name[k], st.steps, st.jac, st.solves));
    PetscCheck(!k || f[k]->cudastep, PETSC_COMM_SELF, PETSC_ERR_PLIB, "the emulated device step was not used");
    if (k) {
      PetscBool ok;
      PetscCall(CheckSolver(f[k], name[k], (PetscBool)(k >= 2), (PetscBool)(k == 3), PETSC_FALSE, &ok));
      if (!ok) *pass = PETSC_FALSE;
    }
  }
  for (PetscInt k = 1; k < 4; k++) {
    for (PetscInt i = 0; i < n; i++) {
      const PetscReal e = PetscAbsReal(R1[0][i] - R1[k][i]), ef = PetscAbsReal(Rf[0][i] - Rf[k][i]);
      if (!(e <= d[k])) d[k] = e; /* a NaN fails */
      if (!(ef <= df[k])) df[k] = ef;
    }
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "cpu vs %s: one period %.3e, frozen replay %.3e (max |dR| / L, tolerance %.1e)\n", name[k],
                          (double)d[k], (double)df[k], (double)tol));
    if (!(d[k] <= tol && df[k] <= tol)) *pass = PETSC_FALSE;
  }
  for (PetscInt k = 0; k < 4; k++) {
    PetscCall(IntegratorDestroy(&in[k]));
    PetscCall(FilamentDestroy(&f[k]));
  }
  PetscCall(PetscFree5(R0, R1[0], R1[1], R1[2], R1[3]));
  PetscCall(PetscFree4(Rf[0], Rf[1], Rf[2], Rf[3]));
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  const char *name[6] = {"cpu", "cuda velocity, host LU", "cuda velocity, device LU", "cuda velocity, device inverse",
                         "cuda velocity, device inverse, resident stages", "cuda velocity, device inverse, resident "
                                                                           "stages as a graph"};
  Filament    f[6];
  Integrator  in[6];
  PetscInt    N = 64, n;
  PetscReal  *R0, *R1[6], T, d[6] = {0, 0, 0, 0, 0, 0}, tol = 1e-7;
  PetscBool   have, emulate = PETSC_FALSE, pass = PETSC_TRUE;

  PetscFunctionBeginUser;
  PetscCall(PetscInitialize(&argc, &argv, NULL, NULL));
  PetscCall(PetscOptionsGetInt(NULL, NULL, "-test_N", &N, NULL));
  PetscCall(PetscOptionsGetReal(NULL, NULL, "-test_tol", &tol, NULL));
  PetscCall(PetscOptionsGetBool(NULL, NULL, "-test_emulate", &emulate, NULL));
  if (emulate) {
    PetscCall(Emulated(N, tol, &pass));
    PetscCall(PetscFinalize());
    return pass ? 0 : 1;
  }
  PetscCall(FilamentCUDAAvailable(&have));
  if (!have) {
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "no CUDA device: skipped\n"));
    PetscCall(PetscFinalize());
    return 77;
  }
  for (PetscInt k = 0; k < 6; k++) {
    PetscLogDouble  t0, t1;
    IntegratorStats st;
    PetscCall(FilamentCreate(PETSC_COMM_SELF, &f[k]));
    PetscCall(FilamentSetBeads(f[k], N, 2));
    f[k]->mobtype = k ? FILAMENT_MOBILITY_CUDA : FILAMENT_MOBILITY_CPU;
    PetscCall(FilamentSetUp(f[k]));
    PetscCall(IntegratorCreate(f[k], &in[k]));
    PetscCall(IntegratorSetFrame(
        in[k], INTEGRATOR_FRAME_LAB)); /* the device paths integrate in lab axes: compare like with like */
    PetscCall(PetscOptionsSetValue(NULL, "-integ_jacobian_type", k >= 2 ? "cuda" : "cpu"));
    PetscCall(PetscOptionsSetValue(NULL, "-integ_step_solver", k >= 3 ? "inverse" : "lu"));
    PetscCall(PetscOptionsSetValue(NULL, "-integ_step_resident", k >= 4 ? "1" : "0"));
    PetscCall(PetscOptionsSetValue(NULL, "-integ_step_graph", k == 5 ? "1" : "0"));
    PetscCall(IntegratorSetFromOptions(in[k]));
    PetscCall(PetscOptionsClearValue(NULL, "-integ_jacobian_type"));
    PetscCall(PetscOptionsClearValue(NULL, "-integ_step_solver"));
    PetscCall(PetscOptionsClearValue(NULL, "-integ_step_resident"));
    PetscCall(PetscOptionsClearValue(NULL, "-integ_step_graph"));
    PetscCall(FilamentGetStateSize(f[k], &n));
    if (!k) PetscCall(PetscMalloc7(n, &R0, n, &R1[0], n, &R1[1], n, &R1[2], n, &R1[3], n, &R1[4], n, &R1[5]));
    PetscCall(FilamentInitialState(f[k], R0));
    PetscCall(FilamentGetPeriod(f[k], &T));
    PetscCall(PetscTime(&t0));
    PetscCall(IntegratorIntegrate(in[k], 0, T, R0, R1[k]));
    PetscCall(PetscTime(&t1));
    PetscCall(IntegratorGetStats(in[k], &st));
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "N = %" PetscInt_FMT " %s: one period %.3f s, %" PetscInt_FMT " steps, %" PetscInt_FMT
                          " RHS, %" PetscInt_FMT " Jacobians\n",
                          N, name[k], t1 - t0, st.steps, st.rhs, st.jac));
    if (k >= 2) {
      PetscBool ok;
      PetscCall(CheckSolver(f[k], name[k], (PetscBool)(k >= 3), (PetscBool)(k >= 4), (PetscBool)(k == 5), &ok));
      if (!ok) pass = PETSC_FALSE;
    }
  }
  for (PetscInt k = 1; k < 6; k++) {
    for (PetscInt i = 0; i < n; i++) {
      const PetscReal e = PetscAbsReal(R1[0][i] - R1[k][i]);
      if (!(e <= d[k])) d[k] = e; /* a NaN fails */
    }
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "one-period map, cpu vs %s: max |R_cpu - R| / L = %.3e (tolerance %.1e)\n",
                          name[k], (double)d[k], (double)tol));
    if (!(d[k] <= tol)) pass = PETSC_FALSE;
  }
  for (PetscInt k = 0; k < 6; k++) {
    PetscCall(IntegratorDestroy(&in[k]));
    PetscCall(FilamentDestroy(&f[k]));
  }
  PetscCall(PetscFree7(R0, R1[0], R1[1], R1[2], R1[3], R1[4], R1[5]));
  PetscCall(PetscFinalize());
  return pass ? 0 : 1;
}

/* -test_emulate (no GPU needed): the device step's path with its kernels' host code and LAPACK
   (-integ_jacobian_emulate) against the CPU path, for one period and for the frozen replay of its steps (the second
   TS, which shares the step matrix), to 1e-8 at N = 32; this checks the integrator's PCSHELL, its refactoring after
   every IJacobian and the sharing, everything of the device step but the device.
   A whole one-period map on the GPU against the CPU: the same integrator from the same start (1) all on the CPU,
   (2) with the velocity from the CUDA kernel (-mobility_type cuda) and the step's Jacobian and LU on the host
   (-integ_jacobian_type cpu), (3) with the velocity, Jacobian, LU and solves on the device (-integ_jacobian_type
   cuda); the end states of (2) and (3) must agree with (1) to the map's accuracy at this tolerance (1e-7).
   Exits 77 (skipped) without a CUDA device. */
#include <private/filamentimpl.h>
#include <integrator.h>

static PetscErrorCode Emulated(PetscInt N, PetscReal tol)
{
  Filament   f[2];
  Integrator in[2];
  PetscInt   n;
  PetscReal *R0, *R1[2], *Rf[2], T, d = 0, df = 0;

  PetscFunctionBeginUser;
  for (PetscInt k = 0; k < 2; k++) {
    IntegratorStats st;
    PetscCall(FilamentCreate(PETSC_COMM_SELF, &f[k]));
    PetscCall(FilamentSetBeads(f[k], N, 2));
    PetscCall(FilamentSetUp(f[k]));
    PetscCall(IntegratorCreate(f[k], &in[k]));
    PetscCall(IntegratorSetFrame(in[k], INTEGRATOR_FRAME_LAB)); /* the device paths integrate in lab axes: compare like with like */
    if (k) {
      PetscCall(PetscOptionsSetValue(NULL, "-integ_jacobian_type", "cuda"));
      PetscCall(PetscOptionsSetValue(NULL, "-integ_jacobian_emulate", "1"));
    }
    PetscCall(IntegratorSetFromOptions(in[k]));
    PetscCall(PetscOptionsClearValue(NULL, "-integ_jacobian_type"));
    PetscCall(PetscOptionsClearValue(NULL, "-integ_jacobian_emulate"));
    PetscCall(FilamentGetStateSize(f[k], &n));
    if (!k) PetscCall(PetscMalloc5(n, &R0, n, &R1[0], n, &R1[1], n, &Rf[0], n, &Rf[1]));
    PetscCall(FilamentInitialState(f[k], R0));
    PetscCall(FilamentGetPeriod(f[k], &T));
    PetscCall(IntegratorIntegrate(in[k], 0, T, R0, R1[k]));
    PetscCall(IntegratorIntegrateFrozen(in[k], R0, Rf[k])); /* the second TS, on the same recorded steps */
    PetscCall(IntegratorGetStats(in[k], &st));
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "N = %" PetscInt_FMT " %s: %" PetscInt_FMT " steps, %" PetscInt_FMT " Jacobians, %" PetscInt_FMT " linear solves\n", N, k ? "emulated device step" : "cpu", st.steps, st.jac, st.solves));
    PetscCheck(!k || f[k]->emuP, PETSC_COMM_SELF, PETSC_ERR_PLIB, "the emulated device step was not used");
  }
  for (PetscInt i = 0; i < n; i++) {
    const PetscReal e = PetscAbsReal(R1[0][i] - R1[1][i]), ef = PetscAbsReal(Rf[0][i] - Rf[1][i]);
    if (!(e <= d)) d = e;
    if (!(ef <= df)) df = ef;
  }
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "cpu vs emulated device step: one period %.3e, frozen replay %.3e (max |dR| / L, tolerance %.1e)\n", (double)d, (double)df, (double)tol));
  for (PetscInt k = 0; k < 2; k++) {
    PetscCall(IntegratorDestroy(&in[k]));
    PetscCall(FilamentDestroy(&f[k]));
  }
  PetscCall(PetscFree5(R0, R1[0], R1[1], Rf[0], Rf[1]));
  PetscCheck(d <= tol && df <= tol, PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED, "the emulated device step differs from the CPU path by more than %g", (double)tol);
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  Filament   f[3];
  Integrator in[3];
  const char *name[3] = {"cpu", "cuda velocity, host LU", "cuda velocity, device LU"};
  PetscInt   N = 64, n;
  PetscReal *R0, *R1[3], T, d[3] = {0, 0, 0}, tol = 1e-7;
  PetscBool  have, emulate = PETSC_FALSE;

  PetscFunctionBeginUser;
  PetscCall(PetscInitialize(&argc, &argv, NULL, NULL));
  PetscCall(PetscOptionsGetInt(NULL, NULL, "-test_N", &N, NULL));
  PetscCall(PetscOptionsGetReal(NULL, NULL, "-test_tol", &tol, NULL));
  PetscCall(PetscOptionsGetBool(NULL, NULL, "-test_emulate", &emulate, NULL));
  if (emulate) {
    PetscCall(Emulated(N, tol));
    PetscCall(PetscFinalize());
    return 0;
  }
  PetscCall(FilamentCUDAAvailable(&have));
  if (!have) {
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "no CUDA device: skipped\n"));
    PetscCall(PetscFinalize());
    return 77;
  }
  for (PetscInt k = 0; k < 3; k++) {
    PetscLogDouble t0, t1;
    IntegratorStats st;
    PetscCall(FilamentCreate(PETSC_COMM_SELF, &f[k]));
    PetscCall(FilamentSetBeads(f[k], N, 2));
    f[k]->mobtype = k ? FILAMENT_MOBILITY_CUDA : FILAMENT_MOBILITY_CPU;
    PetscCall(FilamentSetUp(f[k]));
    PetscCall(IntegratorCreate(f[k], &in[k]));
    PetscCall(IntegratorSetFrame(in[k], INTEGRATOR_FRAME_LAB)); /* the device paths integrate in lab axes: compare like with like */
    PetscCall(PetscOptionsSetValue(NULL, "-integ_jacobian_type", k == 2 ? "cuda" : "cpu"));
    PetscCall(IntegratorSetFromOptions(in[k]));
    PetscCall(PetscOptionsClearValue(NULL, "-integ_jacobian_type"));
    PetscCall(FilamentGetStateSize(f[k], &n));
    if (!k) PetscCall(PetscMalloc4(n, &R0, n, &R1[0], n, &R1[1], n, &R1[2]));
    PetscCall(FilamentInitialState(f[k], R0));
    PetscCall(FilamentGetPeriod(f[k], &T));
    PetscCall(PetscTime(&t0));
    PetscCall(IntegratorIntegrate(in[k], 0, T, R0, R1[k]));
    PetscCall(PetscTime(&t1));
    PetscCall(IntegratorGetStats(in[k], &st));
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "N = %" PetscInt_FMT " %s: one period %.3f s, %" PetscInt_FMT " steps, %" PetscInt_FMT " RHS, %" PetscInt_FMT " Jacobians\n", N, name[k], t1 - t0, st.steps, st.rhs, st.jac));
  }
  for (PetscInt k = 1; k < 3; k++) {
    for (PetscInt i = 0; i < n; i++) {
      const PetscReal e = PetscAbsReal(R1[0][i] - R1[k][i]);
      if (!(e <= d[k])) d[k] = e; /* a NaN fails */
    }
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "one-period map, cpu vs %s: max |R_cpu - R| / L = %.3e (tolerance %.1e)\n", name[k], (double)d[k], (double)tol));
  }
  for (PetscInt k = 0; k < 3; k++) {
    PetscCall(IntegratorDestroy(&in[k]));
    PetscCall(FilamentDestroy(&f[k]));
  }
  PetscCall(PetscFree4(R0, R1[0], R1[1], R1[2]));
  PetscCall(PetscFinalize());
  return d[1] <= tol && d[2] <= tol ? 0 : 1;
}

/* A whole one-period map on the GPU against the CPU: the same integrator from the same start (1) all on the CPU,
   (2) with the velocity from the CUDA kernel (-mobility_type cuda) and the step's Jacobian and LU on the host
   (-integ_jacobian_type cpu), (3) with the velocity, Jacobian, LU and solves on the device (-integ_jacobian_type
   cuda); the end states of (2) and (3) must agree with (1) to the map's accuracy at this tolerance (1e-7).
   Exits 77 (skipped) without a CUDA device. */
#include <private/filamentimpl.h>
#include <integrator.h>

int main(int argc, char **argv)
{
  Filament   f[3];
  Integrator in[3];
  const char *name[3] = {"cpu", "cuda velocity, host LU", "cuda velocity, device LU"};
  PetscInt   N = 64, n;
  PetscReal *R0, *R1[3], T, d[3] = {0, 0, 0}, tol = 1e-7;
  PetscBool  have;

  PetscFunctionBeginUser;
  PetscCall(PetscInitialize(&argc, &argv, NULL, NULL));
  PetscCall(PetscOptionsGetInt(NULL, NULL, "-test_N", &N, NULL));
  PetscCall(PetscOptionsGetReal(NULL, NULL, "-test_tol", &tol, NULL));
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

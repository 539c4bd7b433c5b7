/* A whole one-period map on the GPU against the CPU: the same integrator from the same start with the velocity
   from the CUDA kernel (-mobility_type cuda) and from the CPU code; the end states must agree to the map's
   accuracy at this tolerance (1e-7 at rtol 1e-10). Exits 77 (skipped) without a CUDA device. */
#include <private/filamentimpl.h>
#include <integrator.h>

int main(int argc, char **argv)
{
  Filament   f[2];
  Integrator in[2];
  PetscInt   N = 64, n;
  PetscReal *R0, *R1[2], T, d = 0, scale = 0, tol = 1e-7;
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
  for (PetscInt k = 0; k < 2; k++) {
    PetscLogDouble t0, t1;
    IntegratorStats st;
    PetscCall(FilamentCreate(PETSC_COMM_SELF, &f[k]));
    PetscCall(FilamentSetBeads(f[k], N, 2));
    f[k]->mobtype = k ? FILAMENT_MOBILITY_CUDA : FILAMENT_MOBILITY_CPU;
    PetscCall(FilamentSetUp(f[k]));
    PetscCall(IntegratorCreate(f[k], &in[k]));
    PetscCall(IntegratorSetFromOptions(in[k]));
    PetscCall(FilamentGetStateSize(f[k], &n));
    if (!k) PetscCall(PetscMalloc3(n, &R0, n, &R1[0], n, &R1[1]));
    PetscCall(FilamentInitialState(f[k], R0));
    PetscCall(FilamentGetPeriod(f[k], &T));
    PetscCall(PetscTime(&t0));
    PetscCall(IntegratorIntegrate(in[k], 0, T, R0, R1[k]));
    PetscCall(PetscTime(&t1));
    PetscCall(IntegratorGetStats(in[k], &st));
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "N = %" PetscInt_FMT " %s: one period %.3f s, %" PetscInt_FMT " steps, %" PetscInt_FMT " RHS\n", N, k ? "cuda" : "cpu ", t1 - t0, st.steps, st.rhs));
  }
  for (PetscInt i = 0; i < n; i++) {
    d     = PetscMax(d, PetscAbsReal(R1[0][i] - R1[1][i]));
    scale = PetscMax(scale, PetscAbsReal(R1[0][i]));
  }
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "one-period map, CPU vs CUDA: max |R_cpu - R_cuda| / L = %.3e (tolerance %.1e)\n", (double)d, (double)tol));
  for (PetscInt k = 0; k < 2; k++) {
    PetscCall(IntegratorDestroy(&in[k]));
    PetscCall(FilamentDestroy(&f[k]));
  }
  PetscCall(PetscFree3(R0, R1[0], R1[1]));
  PetscCall(PetscFinalize());
  return d <= tol ? 0 : 1;
}

/* Cost of one filament right-hand side, mobility matrix, dense velocity Jacobian (the implicit step's assembly) and
   the Jacobian applied to 1 and 8 directions without forming it, on this CPU:
     bench_rhs_jacobian -N 256 [-reps 50] [-hydro rpy|local] [any filament option]
   Built on demand: cmake --build build --target bench_rhs_jacobian. The state is the default start plus a smooth
   perturbation (all pairs at generic separations); a checksum of J makes runs comparable. Times are the process's
   CPU time (clock_gettime, CLOCK_PROCESS_CPUTIME_ID): other jobs on a shared machine do not count. */
#include <private/filamentimpl.h>
#include <time.h>

static void CPUTime(PetscReal *t)
{
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  *t = ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv)
{
  Filament  f;
  PetscInt  N = 256, n, reps = 50;
  PetscReal *R, *J, *M, *V, t0, t1, sum = 0;

  PetscFunctionBeginUser;
  PetscCall(PetscInitialize(&argc, &argv, NULL, NULL));
  PetscCall(PetscOptionsGetInt(NULL, NULL, "-N", &N, NULL));
  PetscCall(PetscOptionsGetInt(NULL, NULL, "-reps", &reps, NULL));
  PetscCheck(N >= 3 && reps >= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-N %d -reps %d: need N >= 3 and reps >= 1", (int)N, (int)reps);
  PetscCall(FilamentCreate(PETSC_COMM_SELF, &f));
  PetscCall(FilamentSetBeads(f, N, 2));
  PetscCall(FilamentSetFromOptions(f));
  PetscCall(FilamentSetUp(f));
  PetscCall(FilamentGetStateSize(f, &n));
  PetscCall(PetscMalloc4(n, &R, (n + 1) * (n + 1), &J, n * n, &M, n, &V));
  PetscCall(FilamentInitialState(f, R));
  for (PetscInt i = 0; i < n; i++) R[i] += 0.01 * PetscSinReal(3.0 * i);
  CPUTime(&t0);
  for (PetscInt k = 0; k < reps; k++) PetscCall(FilamentVelocity(f, 0.3, R, V));
  CPUTime(&t1);
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "N %d  RHS             %8.3f ms\n", (int)N, 1e3 * (t1 - t0) / reps));
  CPUTime(&t0);
  for (PetscInt k = 0; k < reps; k++) PetscCall(FilamentMobilityMatrix(f, R, M));
  CPUTime(&t1);
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "N %d  mobility matrix %8.3f ms\n", (int)N, 1e3 * (t1 - t0) / reps));
  CPUTime(&t0);
  for (PetscInt k = 0; k < reps; k++) PetscCall(FilamentVelocityJacobian(f, 0.3, R, n + 1, J));
  CPUTime(&t1);
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "N %d  Jacobian        %8.3f ms\n", (int)N, 1e3 * (t1 - t0) / reps));
  for (PetscInt kb = 1; kb <= 8; kb *= 8) { /* the Jacobian applied to kb directions without forming it */
    PetscReal *dR, *dV;
    PetscCall(PetscMalloc2(n * kb, &dR, n * kb, &dV));
    for (PetscInt i = 0; i < n * kb; i++) dR[i] = PetscSinReal(0.7 * i);
    CPUTime(&t0);
    for (PetscInt k = 0; k < reps; k++) PetscCall(FilamentVelocityJacobianApply(f, 0.3, R, kb, n, dR, dV));
    CPUTime(&t1);
    PetscCall(
      PetscPrintf(PETSC_COMM_SELF, "N %d  J applied to %d   %8.3f ms\n", (int)N, (int)kb, 1e3 * (t1 - t0) / reps));
    PetscCall(PetscFree2(dR, dV));
  }
  for (PetscInt k = 0; k < n; k++)
    for (PetscInt i = 0; i < n; i++) sum += J[k * (n + 1) + i] * (1 + (i + 3 * k) % 7);
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "N %d  checksum of J   %.15e\n", (int)N, (double)sum));
  PetscCall(FilamentDestroy(&f));
  PetscCall(PetscFree4(R, J, M, V));
  PetscCall(PetscFinalize());
  return 0;
}

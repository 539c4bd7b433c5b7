/* Cost of the map's derivative against the map, side by side in one run: one adaptive map (StrobeApply), one frozen
   forward-difference product (-orbit_jacobian fd: one frozen replay), the stored tangent's set-up (one replay with
   a Jacobian and an LU a step), one stored product (central differences inside; Newton's: forward ones), blocks of
   -ndir directions by the stored and by the exact-Jacobian (matrix) paths; and with -orbit_jacobian tangent, the map
   that captures its linearization as it runs and Newton's products from it (no set-up replay). Each cost is
   printed in seconds and in maps; the products are checked against each other. Times are the process's CPU time
   (clock_gettime, CLOCK_PROCESS_CPUTIME_ID), so that other jobs on a shared machine do not count; one thread.
     bench_tangent_cost -N 256 [-ndir 16] [-reps 3] [-skip_matrix] [any orbitfind option]
   (-ndir, not -k: PETSc's option names ignore case, and -k would set the filament's stretching constant -K)
   Built on demand: cmake --build build --target bench_tangent_cost; bench/tangent_cost.sh runs it. */
#include <filament.h>
#include <integrator.h>
#include <strobe.h>
#include <time.h>

static void CPUTime(PetscReal *t)
{
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  *t = ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static PetscReal Dist(PetscInt m, const PetscReal *a, const PetscReal *b, PetscReal *nb)
{
  PetscReal s = 0, t = 0;
  for (PetscInt i = 0; i < m; i++) s += (a[i] - b[i]) * (a[i] - b[i]), t += b[i] * b[i];
  *nb = PetscSqrtReal(t);
  return PetscSqrtReal(s);
}

int main(int argc, char **argv)
{
  Filament    fil;
  Integrator  in;
  Strobe      s;
  PetscInt    m, n, k = 16, reps = 3, p = 1, nsteps;
  PetscReal  *x, *R, *y, *V, *T, *Tm, *d, t0, t1, tmap, T0, nrm;
  PetscBool   skip_matrix = PETSC_FALSE;
  PetscRandom rnd;

  PetscFunctionBeginUser;
  PetscCall(PetscInitialize(&argc, &argv, NULL, NULL));
  PetscCall(PetscOptionsGetInt(NULL, NULL, "-ndir", &k, NULL));
  PetscCall(PetscOptionsGetInt(NULL, NULL, "-reps", &reps, NULL));
  PetscCall(PetscOptionsGetInt(NULL, NULL, "-p", &p, NULL));
  PetscCall(PetscOptionsGetBool(NULL, NULL, "-skip_matrix", &skip_matrix, NULL));
  PetscCheck(k >= 1 && reps >= 1 && p >= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-ndir %d -reps %d -p %d: each must be >= 1", (int)k, (int)reps, (int)p);
  PetscCall(FilamentCreate(PETSC_COMM_SELF, &fil));
  PetscCall(FilamentSetFromOptions(fil));
  PetscCall(FilamentSetUp(fil));
  PetscCall(IntegratorCreate(fil, &in));
  PetscCall(IntegratorSetFromOptions(in));
  PetscCall(StrobeCreate(in, &s));
  PetscCall(StrobeSetOptionsPrefix(s, "orbit_")); /* the programs' -orbit_* map options */
  PetscCall(StrobeSetPeriods(s, p));
  PetscCall(StrobeSetFromOptions(s));
  PetscCall(StrobeGetSize(s, &m));
  PetscCall(FilamentGetStateSize(fil, &n));
  PetscCall(PetscMalloc7(m, &x, n, &R, m, &y, m * k, &V, m * k, &T, m * k, &Tm, m, &d));
  /* a buckled start: the perturbed filament after one period */
  PetscCall(FilamentInitialState(fil, R));
  PetscCall(FilamentGetPeriod(fil, &T0));
  PetscCall(IntegratorIntegrate(in, 0, T0, R, R));
  PetscCall(StrobeFromPositions(s, R, x));
  PetscCall(PetscRandomCreate(PETSC_COMM_SELF, &rnd));
  PetscCall(PetscRandomSetInterval(rnd, -1, 1));
  for (PetscInt i = 0; i < m * k; i++) PetscCall(PetscRandomGetValueReal(rnd, &V[i]));
  PetscCall(PetscRandomDestroy(&rnd));

  CPUTime(&t0);
  for (PetscInt r = 0; r < reps; r++) PetscCall(StrobeApply(s, x, y));
  CPUTime(&t1);
  tmap = (t1 - t0) / reps;
  PetscCall(IntegratorGetRecordedSteps(in, &nsteps));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "N %d, m %d, p %d, %d steps\n", (int)(n / 2), (int)m, (int)p, (int)nsteps));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "%-40s %9.3f s  %6.3f maps\n", "map (adaptive, recorded)", tmap, 1.0));

  PetscCall(StrobeSetJacobian(s, STROBE_JACOBIAN_FD));
  PetscCall(StrobeDerivative(s, V, d)); /* the first replays the base once per record */
  CPUTime(&t0);
  for (PetscInt r = 0; r < reps; r++) PetscCall(StrobeDerivative(s, V, d));
  CPUTime(&t1);
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "%-40s %9.3f s  %6.3f maps\n", "product, frozen forward difference",
                        (t1 - t0) / reps, (t1 - t0) / reps / tmap));

  PetscCall(StrobeSetTangentPath(s, STROBE_TANGENT_PATH_STORED));
  CPUTime(&t0);
  PetscCall(StrobeTangent(s, 1, V, T)); /* set-up and one product */
  CPUTime(&t1);
  {
    const PetscReal tsetup_and_one = t1 - t0;
    CPUTime(&t0);
    for (PetscInt r = 0; r < reps; r++) PetscCall(StrobeTangent(s, 1, V, T));
    CPUTime(&t1);
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "%-40s %9.3f s  %6.3f maps\n", "stored tangent: set-up",
                          tsetup_and_one - (t1 - t0) / reps, (tsetup_and_one - (t1 - t0) / reps) / tmap));
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "%-40s %9.3f s  %6.3f maps\n", "stored tangent: one product",
                          (t1 - t0) / reps, (t1 - t0) / reps / tmap));
  }
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "  |forward difference - stored| / |stored| = %.2e\n",
                        (double)(Dist(m, d, T, &nrm) / nrm)));
  CPUTime(&t0);
  for (PetscInt r = 0; r < reps; r++) PetscCall(StrobeTangentNewton(s, V, d));
  CPUTime(&t1);
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "%-40s %9.3f s  %6.3f maps\n", "stored tangent, Newton's: one product",
                        (t1 - t0) / reps, (t1 - t0) / reps / tmap));
  PetscCall(
      PetscPrintf(PETSC_COMM_SELF, "  |Newton's - stored| / |stored| = %.2e\n", (double)(Dist(m, d, T, &nrm) / nrm)));
  { /* Newton's products with -orbit_jacobian tangent: the map captures its linearization, no set-up replay */
    PetscReal *dc;
    PetscCall(PetscMalloc1(m, &dc));
    PetscCall(StrobeSetJacobian(s, STROBE_JACOBIAN_TANGENT));
    PetscCall(StrobeApply(s, x, y)); /* first touch of the kept buffers */
    CPUTime(&t0);
    for (PetscInt r = 0; r < reps; r++) PetscCall(StrobeApply(s, x, y));
    CPUTime(&t1);
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "%-40s %9.3f s  %6.3f maps\n", "map capturing its linearization",
                          (t1 - t0) / reps, (t1 - t0) / reps / tmap));
    CPUTime(&t0);
    PetscCall(StrobeTangentNewton(s, V, dc));
    CPUTime(&t1);
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "%-40s %9.3f s  %6.3f maps\n", "captured, Newton's: first product",
                          t1 - t0, (t1 - t0) / tmap));
    CPUTime(&t0);
    for (PetscInt r = 0; r < reps; r++) PetscCall(StrobeTangentNewton(s, V, dc));
    CPUTime(&t1);
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "%-40s %9.3f s  %6.3f maps\n", "captured, Newton's: one product",
                          (t1 - t0) / reps, (t1 - t0) / reps / tmap));
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "  |captured Newton's - stored| / |stored| = %.2e\n",
                          (double)(Dist(m, dc, T, &nrm) / nrm)));
    PetscCall(StrobeSetJacobian(s, STROBE_JACOBIAN_FD));
    PetscCall(PetscFree(dc));
  }
  CPUTime(&t0);
  PetscCall(StrobeTangent(s, k, V, T));
  CPUTime(&t1);
  {
    char what[64];
    PetscCall(PetscSNPrintf(what, sizeof(what), "stored tangent: block of %d", (int)k));
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "%-40s %9.3f s  %6.3f maps\n", what, t1 - t0, (t1 - t0) / tmap));
  }
  if (!skip_matrix) {
    PetscReal worst = 0;
    char      what[64];
    PetscCall(StrobeSetTangentPath(s, STROBE_TANGENT_PATH_MATRIX));
    CPUTime(&t0);
    PetscCall(StrobeTangent(s, k, V, Tm));
    CPUTime(&t1);
    PetscCall(PetscSNPrintf(what, sizeof(what), "exact-Jacobian tangent: block of %d", (int)k));
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "%-40s %9.3f s  %6.3f maps\n", what, t1 - t0, (t1 - t0) / tmap));
    for (PetscInt j = 0; j < k; j++) worst = PetscMax(worst, Dist(m, &T[j * m], &Tm[j * m], &nrm) / nrm);
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "  max over the block |stored - exact| / |exact| = %.2e\n", (double)worst));
  }
  PetscCall(PetscFree7(x, R, y, V, T, Tm, d));
  PetscCall(StrobeDestroy(&s));
  PetscCall(IntegratorDestroy(&in));
  PetscCall(FilamentDestroy(&fil));
  PetscCall(PetscFinalize());
  return 0;
}

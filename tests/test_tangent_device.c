/* The block tangent where the device step's matrices are (FilamentCUDATangentSteps, cuda/ofcuda_step.cu's block_*)
   against the CPU's block tangent (src/tangent.c, TangentStep, itself checked against central differences by
   test_tangent). The same map, the same record of steps, the same directions: only where the stage Jacobians are
   assembled, multiplied and factored differs (-integ_tangent_device 1 against 0). What separates the two is the
   rounding of the second-derivative term K_i, the central difference of two Jacobians along the stage increment over
   a step of 3e-3 bond lengths (src/tangent.c): without K_i the two agree to 6e-9 at N = 64, with it to 1.4e-6; and
   the CPU path against itself with that step 1.001 times longer (which changes K_i's truncation by 0.2 %, its
   rounding wholly) differs by 1.2e-6, its multipliers by 3.9e-7. So each path carries that noise, and the test asks
   for agreement to that level: columns to -test_tol (default 3e-7: 1.2e-10 seen at N = 16, 8e-8 at N = 32, 1.4e-6
   at N = 64), and with every direction (the whole monodromy) the multipliers with |m| >= 1e-3 to -test_mtol
   (default 1e-6: 1.6e-10 at N = 16, 3.9e-8 at N = 32, 1.1e-6 at N = 64).
   -test_emulate: the device object on the host (the kernels' own per-block code, BLAS and LAPACK), no GPU needed; it
   checks the block's logic (stage coefficients, the kept matrix and its difference, the solves, the advance).
   Without it: on the GPU, with the velocity there (-mobility_type cuda); exits 77 (skipped) without a CUDA device.
   Both time the two paths. -test_N beads (default 16 emulated, 64 on the GPU), -test_k directions (default: every
   shape direction, the whole monodromy), -test_p periods. */
#include <filament.h>
#include <integrator.h>
#include <strobe.h>
#include <petscblaslapack.h>
#include <private/filamentimpl.h>
#include <private/program.h>

#include "check.h"

static PetscErrorCode Tangent(const char *opts, PetscInt p, PetscInt *mout, PetscInt *k, PetscReal **V, PetscReal **T,
                              PetscLogDouble *tmap, PetscLogDouble *ttan)
{
  PetscOptions   opt;
  ProgramMap     map;
  PetscInt       m, n;
  PetscReal     *x, *R, *y, T0;
  PetscLogDouble t0, t1, t2;

  PetscFunctionBeginUser;
  PetscCall(CheckOptionsPush(NULL, opts, &opt));
  PetscCall(ProgramMapCreate(p, NULL, &map));
  PetscCall(StrobeGetSize(map.strobe, &m));
  PetscCall(FilamentGetStateSize(map.fil, &n));
  PetscCall(PetscMalloc3(m, &x, n, &R, m, &y));
  PetscCall(FilamentInitialState(map.fil, R));
  PetscCall(FilamentGetPeriod(map.fil, &T0));
  PetscCall(IntegratorIntegrate(map.in, 0, T0, R, R)); /* a buckled start: one period of the perturbed filament */
  PetscCall(StrobeFromPositions(map.strobe, R, x));
  *mout = m;
  if (*k <= 0 || *k > m) *k = m;
  if (!*V) { /* the first call draws the directions, the second reuses them */
    PetscRandom rnd;
    PetscCall(PetscMalloc1(m * *k, V));
    PetscCall(PetscRandomCreate(PETSC_COMM_SELF, &rnd));
    PetscCall(PetscRandomSetInterval(rnd, -1, 1));
    for (PetscInt i = 0; i < m * *k; i++) PetscCall(PetscRandomGetValueReal(rnd, &(*V)[i]));
    PetscCall(PetscRandomDestroy(&rnd));
  }
  PetscCall(PetscMalloc1(m * *k, T));
  PetscCall(PetscTime(&t0));
  PetscCall(StrobeApply(map.strobe, x, y));
  PetscCall(PetscTime(&t1));
  PetscCall(StrobeSetTangentPath(map.strobe, STROBE_TANGENT_PATH_MATRIX));
  PetscCall(StrobeTangent(map.strobe, *k, *V, *T));
  PetscCall(PetscTime(&t2));
  *tmap = t1 - t0, *ttan = t2 - t1;
  PetscCall(PetscFree3(x, R, y));
  PetscCall(CheckOptionsUsed(opt));
  PetscCall(ProgramMapDestroy(&map));
  PetscCall(CheckOptionsPop(&opt));
  PetscFunctionReturn(0);
}

/* The multipliers of the m x m monodromy T (every eigenvalue, LAPACK geev), largest modulus first */
static PetscErrorCode Multipliers(PetscInt m, const PetscReal T[], PetscReal re[], PetscReal im[])
{
  PetscBLASInt bm, lwork, info, one = 1;
  PetscReal   *A, *work, dummy;

  PetscFunctionBeginUser;
  PetscCall(PetscBLASIntCast(m, &bm));
  lwork = 4 * bm;
  PetscCall(PetscMalloc2(m * m, &A, lwork, &work));
  PetscCall(PetscArraycpy(A, T, m * m));
  PetscCallBLAS("LAPACKgeev",
                LAPACKgeev_("N", "N", &bm, A, &bm, re, im, &dummy, &one, &dummy, &one, work, &lwork, &info));
  PetscCheck(!info, PETSC_COMM_SELF, PETSC_ERR_LIB, "LAPACK geev failed with info %d", (int)info);
  for (PetscInt i = 1; i < m; i++) /* insertion sort by modulus, descending */
    for (PetscInt j = i; j > 0 && PetscHypotReal(re[j], im[j]) > PetscHypotReal(re[j - 1], im[j - 1]); j--) {
      PetscReal t = re[j];
      re[j] = re[j - 1], re[j - 1] = t, t = im[j], im[j] = im[j - 1], im[j - 1] = t;
    }
  PetscCall(PetscFree2(A, work));
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  PetscInt       N = 0, k = 0, p = 1, m;
  PetscReal      tol = 3e-7, mtol = 1e-6, *V = NULL, *T[2], worst = 0;
  PetscBool      emulate = PETSC_FALSE, have;
  PetscLogDouble tmap[2], ttan[2];
  char           opts[2][512];

  PetscCall(PetscInitialize(&argc, &argv, NULL, NULL));
  PetscCall(PetscOptionsGetInt(NULL, NULL, "-test_N", &N, NULL));
  PetscCall(PetscOptionsGetInt(NULL, NULL, "-test_k", &k, NULL));
  PetscCall(PetscOptionsGetInt(NULL, NULL, "-test_p", &p, NULL));
  PetscCall(PetscOptionsGetReal(NULL, NULL, "-test_tol", &tol, NULL));
  PetscCall(PetscOptionsGetReal(NULL, NULL, "-test_mtol", &mtol, NULL));
  PetscCall(PetscOptionsGetBool(NULL, NULL, "-test_emulate", &emulate, NULL));
  if (!emulate) {
    PetscCall(FilamentCUDAAvailable(&have));
    if (!have) {
      PetscCall(PetscPrintf(PETSC_COMM_SELF, "no CUDA device: skipped\n"));
      PetscCall(PetscFinalize());
      return 77;
    }
  }
  if (!N) N = emulate ? 16 : 64;
  for (PetscInt d = 0; d < 2; d++)
    PetscCall(PetscSNPrintf(opts[d], sizeof(opts[d]),
                            "-N %d -mu 2e5 -sigma 0.75 -init_perturb 3e-2 -orbit_space shape -integ_frame lab "
                            "-integ_jacobian_type cuda %s -integ_tangent_device %d",
                            (int)N, emulate ? "-integ_jacobian_emulate" : "-mobility_type cuda", (int)d));
  for (PetscInt d = 0; d < 2; d++) PetscCall(Tangent(opts[d], p, &m, &k, &V, &T[d], &tmap[d], &ttan[d]));
  for (PetscInt j = 0; j < k; j++) {
    PetscReal dd = 0, nn = 0;
    for (PetscInt i = 0; i < m; i++) {
      const PetscReal e = T[1][j * m + i] - T[0][j * m + i];
      dd += e * e, nn += T[0][j * m + i] * T[0][j * m + i];
    }
    worst = PetscMax(worst, PetscSqrtReal(dd / nn));
  }
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "N = %d, p = %d, %d directions, %s: the map %.2f s; the block tangent on the CPU %.2f s, "
                        "on the device step's object %.2f s (%.1fx); largest column difference %.2e (tolerance %.0e)\n",
                        (int)N, (int)p, (int)k, emulate ? "emulated on the host" : "GPU", (double)tmap[0],
                        (double)ttan[0], (double)ttan[1], (double)(ttan[0] / ttan[1]), (double)worst, (double)tol));
  CHECK(worst <= tol, "the device block tangent differs from the CPU's by %.2e > %.0e\n", (double)worst, (double)tol);
  if (k == m) { /* the whole monodromy: its leading multipliers (|m| >= 1e-3, at most 8) from both, to mtol */
    PetscReal *re[2], *im[2], mworst = 0;
    PetscInt   nlead = 0;
    for (PetscInt d = 0; d < 2; d++) {
      PetscCall(PetscMalloc2(m, &re[d], m, &im[d]));
      PetscCall(Multipliers(m, T[d], re[d], im[d]));
    }
    for (PetscInt i = 0; i < PetscMin(m, 8) && PetscHypotReal(re[0][i], im[0][i]) >= 1e-3; i++, nlead++) {
      PetscReal best = PETSC_MAX_REAL;
      for (PetscInt j = 0; j < m; j++) best = PetscMin(best, PetscHypotReal(re[1][j] - re[0][i], im[1][j] - im[0][i]));
      mworst = PetscMax(mworst, best);
    }
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "  leading multiplier %.10f%+.10fi; the %d with |m| >= 1e-3 agree to %.2e (tolerance %.0e)\n",
                          (double)re[0][0], (double)im[0][0], (int)nlead, (double)mworst, (double)mtol));
    CHECK(nlead > 0 && mworst <= mtol, "the device monodromy's multipliers differ from the CPU's by %.2e > %.0e\n",
          (double)mworst, (double)mtol);
    for (PetscInt d = 0; d < 2; d++) PetscCall(PetscFree2(re[d], im[d]));
  }
  PetscCall(PetscFree(V));
  PetscCall(PetscFree(T[0]));
  PetscCall(PetscFree(T[1]));
  PetscCall(PetscFinalize());
  return failures ? 1 : 0;
}

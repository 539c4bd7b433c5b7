/* Unit test of the map's tangent (StrobeTangent, src/tangent.c) against the central frozen difference
   (StrobeDerivativeStep) on random directions, for curvature and shape unknowns, lab and corotating axes, one and two
   legs, at a straight and a buckled start. Properties:
   (a) the difference between tangent and central difference falls at the difference's order, O(h^2): at least
       30x per decade of h (100x in exact arithmetic), from h = 1e-2 relative down to where rounding stops it;
   (b) at its best step the central difference agrees with the tangent to 3e-7 relative in shape unknowns and 1e-6
       in curvature unknowns, whose differences carry more rounding (without the second-derivative terms K_i of
       src/tangent.c the difference stops falling at 1e-5 to 5e-4 instead);
   (c) a block of k directions gives the columns of k single products to 1e-8 (the same operations, in BLAS3 and
       BLAS2 order: rounding that the map's sensitivity amplifies, 4e-10 at N = 48);
   (d) the tangent is linear: T(2 v1 - 3 v2) = 2 T v1 - 3 T v2 to 1e-8;
   (e) the stored path (IntegratorLinearization: analytic products and kept factors) agrees with the exact one to
       twice the tolerance of (b) (seen: 1e-10..3e-7), its block columns with its single products to the same (the
       rounding differs with the order of the solves: up to 4e-9 seen), and Newton's cheaper product (a forward
       difference in the second-derivative term) with the exact one to the same (seen: 1.5e-10..4.5e-7);
   At N = 256 (and any N) the same runs by hand: test_tangent -check_N 256 (bench/tangent_check.sh).
   (f) the linearization the map captures as it runs (-orbit_jacobian tangent) gives the replayed one's products to
       1e-7 (rounding that the map amplifies, as in (c): seen 4e-14..3.5e-9), with no replay. */
#include <filament.h>
#include <integrator.h>
#include <strobe.h>
#include <private/program.h>

#include "check.h"

static PetscReal Norm(PetscInt m, const PetscReal *a)
{
  PetscReal s = 0;
  for (PetscInt i = 0; i < m; i++) s += a[i] * a[i];
  return PetscSqrtReal(s);
}

static PetscReal Dist(PetscInt m, const PetscReal *a, const PetscReal *b)
{
  PetscReal s = 0;
  for (PetscInt i = 0; i < m; i++) s += (a[i] - b[i]) * (a[i] - b[i]);
  return PetscSqrtReal(s);
}

static PetscInt hfirst = 0; /* the first difference step: 1 (1e-3) with -check_N, where 1e-2 of |x| tangles the beads
                              and a failed frozen replay leaves its step out (printed as 0) */

static PetscErrorCode RunCase(const char *name, const char *opts, PetscInt p, PetscInt legs, PetscBool buckled,
                              PetscReal tol)
{
  PetscOptions opt;
  ProgramMap   map;
  Filament     fil;
  Integrator   in;
  Strobe       s;
  PetscInt     m, n;
  PetscReal   *x, *R, *y, *V, *T, *T1, *D, err[6], *w;
  PetscRandom  rnd;
  const PetscInt k = 3;
  const PetscReal hs[6] = {1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7};

  PetscFunctionBeginUser;
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "--- %s: %s, p %d, legs %d, %s start\n", name, opts, (int)p, (int)legs,
                        buckled ? "buckled" : "straight"));
  PetscCall(CheckOptionsPush(NULL, opts, &opt));
  PetscCall(ProgramMapCreate(p, NULL, &map)); /* the programs' chain, -orbit_* map options */
  fil = map.fil;
  in  = map.in;
  s   = map.strobe;
  PetscCall(StrobeSetLegs(s, legs));
  PetscCall(StrobeGetSize(s, &m));
  PetscCall(FilamentGetStateSize(fil, &n));
  PetscCall(PetscMalloc7(m, &x, n, &R, m, &y, m * k, &V, m * k, &T, m * k, &T1, m, &D));
  PetscCall(PetscMalloc1(m, &w));
  PetscCall(FilamentInitialState(fil, R)); /* straight along -init_angle with the -init_perturb mode */
  if (buckled) { /* a buckled shape: evolve the perturbed filament for one period */
    PetscReal T0;
    PetscCall(FilamentGetPeriod(fil, &T0));
    PetscCall(IntegratorIntegrate(in, 0, T0, R, R));
  }
  PetscCall(StrobeFromPositions(s, R, x));
  PetscCall(StrobeApply(s, x, y));
  PetscCall(PetscRandomCreate(PETSC_COMM_SELF, &rnd));
  PetscCall(PetscRandomSetInterval(rnd, -1, 1));
  for (PetscInt i = 0; i < m * k; i++) PetscCall(PetscRandomGetValueReal(rnd, &V[i]));
  PetscCall(PetscRandomDestroy(&rnd));

  PetscCall(StrobeSetTangentPath(s, STROBE_TANGENT_PATH_MATRIX));
  PetscCall(StrobeTangent(s, k, V, T)); /* the block */
  for (PetscInt j = 0; j < k; j++) {
    PetscReal d;
    PetscCall(StrobeTangent(s, 1, &V[j * m], &T1[j * m]));
    d = Dist(m, &T[j * m], &T1[j * m]) / Norm(m, &T1[j * m]);
    CHECK(d <= 1e-8, "%s: block column %d differs from the single product by %.2e > 1e-8\n", name, (int)j, (double)d);
  }
  for (PetscInt i = 0; i < m; i++) w[i] = 2 * V[i] - 3 * V[m + i];
  PetscCall(StrobeTangent(s, 1, w, D));
  for (PetscInt i = 0; i < m; i++) w[i] = 2 * T[i] - 3 * T[m + i];
  {
    const PetscReal d = Dist(m, D, w) / Norm(m, w);
    CHECK(d <= 1e-8, "%s: the tangent is not linear: %.2e > 1e-8\n", name, (double)d);
  }
  for (PetscInt j = 0; j < k; j++) {
    PetscReal best = PETSC_MAX_REAL, rich = PETSC_MAX_REAL; /* rich: the difference's own error, min |D(h) - D(h/10)| */
    PetscBool have = PETSC_FALSE;
    for (PetscInt q = 0; q < hfirst; q++) err[q] = 0;
    for (PetscInt q = hfirst; q < 6; q++) {
      PetscErrorCode ierr;
      if (hfirst) PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, NULL)); /* large N: see below */
      ierr = StrobeDerivativeStep(s, &V[j * m], hs[q], D);
      if (hfirst) PetscCall(PetscPopErrorHandler());
      if (ierr) { /* a random direction this rough can tangle the beads of a frozen replay: that step is left out */
        PetscCheck(hfirst, PETSC_COMM_SELF, ierr, "the frozen replay failed at h = %g", (double)hs[q]);
        err[q] = 0;
        continue;
      }
      err[q] = Dist(m, D, &T[j * m]) / Norm(m, &T[j * m]);
      best   = PetscMin(best, err[q]);
      if (have) rich = PetscMin(rich, Dist(m, D, w) / Norm(m, &T[j * m]));
      PetscCall(PetscArraycpy(w, D, m));
      have = PETSC_TRUE;
    }
    PetscCall(PetscPrintf(
        PETSC_COMM_SELF,
        "    direction %d: |T v| %.4e, |central(h) - T v|/|T v| at h = 1e-2..1e-7: %.1e %.1e %.1e %.1e %.1e %.1e\n",
        (int)j, (double)Norm(m, &T[j * m]), (double)err[0], (double)err[1], (double)err[2], (double)err[3],
        (double)err[4], (double)err[5]));
    for (PetscInt q = hfirst; q + 1 < 6 && err[q + 1] > best; q++) /* the truncation side, above the minimum */
      if (err[q] > 0 && err[q + 1] > 0 && err[q] >= 100 * best)
        CHECK(err[q + 1] <= err[q] / 30, "%s: from h = %g to %g the difference fell only %.1fx (O(h^2): 100x)\n", name,
              (double)hs[q], (double)hs[q + 1], (double)(err[q] / err[q + 1]));
    if (hfirst) { /* large N: rough random directions make the difference itself poor; within its own error */
      PetscCall(PetscPrintf(PETSC_COMM_SELF,
                            "    direction %d: the difference's own error (min |D(h) - D(h/10)|) %.1e\n", (int)j,
                            (double)rich));
      CHECK(best <= PetscMax(tol, 2 * rich),
            "%s: the central difference agrees with the tangent only to %.2e > max(%g, 2 x its own error %.1e)\n", name,
            (double)best, (double)tol, (double)rich);
    } else
      CHECK(best <= tol, "%s: the central difference agrees with the tangent only to %.2e > %g\n", name, (double)best,
            (double)tol);
  }
  { /* the stored path (analytic products, kept factors) against the exact one, block and single */
    PetscCall(StrobeSetTangentPath(s, STROBE_TANGENT_PATH_STORED));
    PetscCall(StrobeTangent(s, k, V, T1));
    for (PetscInt j = 0; j < k; j++) {
      PetscReal d = Dist(m, &T1[j * m], &T[j * m]) / Norm(m, &T[j * m]), e;
      PetscCall(StrobeTangent(s, 1, &V[j * m], D));
      e = Dist(m, D, &T1[j * m]) / Norm(m, &T1[j * m]);
      PetscCall(PetscPrintf(PETSC_COMM_SELF, "    direction %d: stored vs exact %.2e, stored block vs single %.2e\n",
                            (int)j, (double)d, (double)e));
      CHECK(d <= 2 * tol, "%s: the stored tangent differs from the exact one by %.2e > %g\n", name, (double)d,
            (double)(2 * tol));
      CHECK(e <= 2 * tol, "%s: the stored tangent's block column %d differs from its single product by %.2e > %g\n",
            name, (int)j, (double)e, (double)(2 * tol));
      PetscCall(StrobeTangentNewton(s, &V[j * m], D));
      d = Dist(m, D, &T[j * m]) / Norm(m, &T[j * m]);
      PetscCall(PetscPrintf(PETSC_COMM_SELF, "    direction %d: Newton's vs exact %.2e\n", (int)j, (double)d));
      CHECK(d <= 2 * tol, "%s: Newton's tangent product differs from the exact one by %.2e > %g\n", name, (double)d,
            (double)(2 * tol));
    }
  }
  { /* (f) the linearization captured from the map as it runs (Newton's products by the tangent) against the one the
       replay sets up: the same steps, so the same products up to rounding; and no replay is made for it */
    PetscInt nlin0, nlin1;
    PetscCall(StrobeSetTangentPath(s, STROBE_TANGENT_PATH_STORED));
    PetscCall(StrobeTangent(s, k, V, T1)); /* replayed (the record was made with -orbit_jacobian fd) */
    PetscCall(StrobeSetJacobian(s, STROBE_JACOBIAN_TANGENT));
    PetscCall(StrobeApply(s, x, y));
    PetscCall(StrobeGetTangentCounts(s, NULL, &nlin0));
    PetscCall(StrobeTangent(s, k, V, T));
    PetscCall(StrobeGetTangentCounts(s, NULL, &nlin1));
    CHECK(nlin1 == nlin0, "%s: the captured linearization was replayed (%d set-ups)\n", name, (int)(nlin1 - nlin0));
    for (PetscInt j = 0; j < k; j++) {
      const PetscReal d = Dist(m, &T[j * m], &T1[j * m]) / Norm(m, &T1[j * m]);
      PetscCall(PetscPrintf(PETSC_COMM_SELF, "    direction %d: captured vs replayed %.2e\n", (int)j, (double)d));
      CHECK(d <= 1e-7, "%s: the captured tangent differs from the replayed one by %.2e > 1e-7\n", name, (double)d);
    }
    PetscCall(StrobeSetJacobian(s, STROBE_JACOBIAN_FD));
  }
  PetscCall(PetscFree7(x, R, y, V, T, T1, D));
  PetscCall(PetscFree(w));
  PetscCall(CheckOptionsUsed(opt));
  PetscCall(ProgramMapDestroy(&map));
  PetscCall(CheckOptionsPop(&opt));
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  PetscInt  checkN = 0;
  PetscBool big;

  PetscCall(PetscInitialize(&argc, &argv, NULL, NULL));
  PetscCall(PetscOptionsGetInt(NULL, NULL, "-check_N", &checkN, &big));
  if (big) { /* bench/tangent_check.sh: the same properties at a large N (the default scene), buckled and straight */
    char o[4][160];
    PetscCheck(checkN >= 3, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-check_N %d: must be >= 3", (int)checkN);
    hfirst = 1;
    PetscCall(PetscSNPrintf(o[0], sizeof(o[0]), "-N %d -mu 8.4e5 -sigma 0.75 -init_perturb 3e-2 -orbit_space shape",
                            (int)checkN));
    PetscCall(PetscSNPrintf(o[1], sizeof(o[1]), "-N %d -mu 8.4e5 -sigma 0.75 -init_perturb 3e-2 -orbit_space curvature",
                            (int)checkN));
    PetscCall(
        PetscSNPrintf(o[2], sizeof(o[2]), "-N %d -mu 1e5 -sigma 0.75 -init_perturb 0 -orbit_space shape", (int)checkN));
    PetscCall(PetscSNPrintf(o[3], sizeof(o[3]), "-N %d -mu 1e5 -sigma 0.75 -init_perturb 0 -orbit_space curvature",
                            (int)checkN));
    PetscCall(RunCase("shape buckled", o[0], 1, 1, PETSC_TRUE, 3e-6));
    PetscCall(RunCase("curvature buckled", o[1], 1, 1, PETSC_TRUE, 3e-6));
    PetscCall(RunCase("shape straight", o[2], 1, 1, PETSC_FALSE, 3e-6));
    PetscCall(RunCase("curvature straight", o[3], 1, 1, PETSC_FALSE, 3e-6));
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "test_tangent -check_N %d: %s\n", (int)checkN,
                          failures ? "FAILED" : "all properties hold"));
    PetscCall(PetscFinalize());
    return failures ? 1 : 0;
  }
  PetscCall(RunCase("curvature N = 32", "-N 32 -mu 3e5 -sigma 0.75 -init_perturb 3e-2 -orbit_space curvature", 1, 1,
                    PETSC_TRUE, 1e-6));
  PetscCall(RunCase("shape corotating buckled", "-N 16 -mu 2e5 -sigma 0.75 -init_perturb 3e-2 -orbit_space shape", 1, 1,
                    PETSC_TRUE, 3e-7));
  PetscCall(RunCase("curvature corotating buckled",
                    "-N 16 -mu 2e5 -sigma 0.75 -init_perturb 3e-2 -orbit_space curvature", 1, 1, PETSC_TRUE, 1e-6));
  PetscCall(RunCase("shape lab buckled",
                    "-N 16 -mu 2e5 -sigma 0.75 -init_perturb 3e-2 -orbit_space shape -integ_frame lab", 1, 1,
                    PETSC_TRUE, 3e-7));
  PetscCall(RunCase("curvature lab straight",
                    "-N 16 -mu 1e5 -sigma 0.75 -init_perturb 0 -orbit_space curvature -integ_frame lab", 1, 1,
                    PETSC_FALSE, 1e-6));
  PetscCall(RunCase("shape corotating straight", "-N 16 -mu 1e5 -sigma 0.75 -init_perturb 0 -orbit_space shape", 1, 1,
                    PETSC_FALSE, 3e-7));
  PetscCall(RunCase("shape two legs", "-N 12 -mu 2e5 -sigma 0.75 -init_perturb 3e-2 -orbit_space shape", 2, 2,
                    PETSC_TRUE, 3e-7));
  PetscCall(RunCase("curvature two legs", "-N 12 -mu 2e5 -sigma 0.75 -init_perturb 3e-2 -orbit_space curvature", 2, 2,
                    PETSC_TRUE, 1e-6));
  PetscCall(RunCase("shape N = 48", "-N 48 -mu 6.44e5 -sigma 0.5 -init_perturb 3e-2 -orbit_space shape", 1, 1,
                    PETSC_TRUE, 1e-6));
  PetscCall(RunCase("shape 3-D lab", "-N 10 -dim 3 -mu 2e5 -sigma 0.75 -init_perturb 3e-2 -orbit_space shape", 1, 1,
                    PETSC_TRUE, 3e-7));
  if (failures) PetscCall(PetscPrintf(PETSC_COMM_SELF, "test_tangent: %d failure(s)\n", (int)failures));
  else PetscCall(PetscPrintf(PETSC_COMM_SELF, "test_tangent: all properties hold\n"));
  PetscCall(PetscFinalize());
  return failures ? 1 : 0;
}

/* test_crossings: which special points ContinuationCrossings() reports between two neighbouring branch points, on
   synthetic multiplier sets: a complex pair leaving the unit circle (Neimark-Sacker), a real multiplier crossing +1
   (branch point) or -1 (period doubling), a fold with its own +1 crossing, a complex pair that splits into two reals
   outside the circle (no bifurcation), a pair inside that splits with one real leaving (+1 crossing), and no
   multipliers (folds only). The location of each point on a real branch is tested by tests/cont.cmake. */
#include <continuation.h>
#include "check.h"

/* a point with multipliers given as (re, im) pairs; a complex pair is given once and stored with its conjugate */
static void Point(ContinuationPoint *p, PetscInt n, const PetscReal z[])
{
  PetscMemzero(p, sizeof(*p));
  for (PetscInt i = 0; i < n; i++) {
    p->mult[2 * p->nmult]     = z[2 * i];
    p->mult[2 * p->nmult + 1] = z[2 * i + 1];
    p->nmult++;
    if (z[2 * i + 1] != 0) {
      p->mult[2 * p->nmult]     = z[2 * i];
      p->mult[2 * p->nmult + 1] = -z[2 * i + 1];
      p->nmult++;
    }
  }
}

static PetscErrorCode Expect(const char *what, const ContinuationPoint *p0, const ContinuationPoint *p1, PetscBool fold,
                             PetscBool efold, PetscBool ebp, PetscBool epd, PetscBool ens)
{
  PetscBool has[CONT_POINT_NS + 1];

  PetscFunctionBeginUser;
  PetscCall(ContinuationCrossings(p0, p1, fold, has));
  CHECK(has[CONT_POINT_FOLD] == efold && has[CONT_POINT_BP] == ebp && has[CONT_POINT_PD] == epd &&
            has[CONT_POINT_NS] == ens,
        "%s: fold %d bp %d pd %d ns %d, expected %d %d %d %d\n", what, has[CONT_POINT_FOLD], has[CONT_POINT_BP],
        has[CONT_POINT_PD], has[CONT_POINT_NS], efold, ebp, epd, ens);
  PetscFunctionReturn(0);
}

/* The test function of the crossing of `type` between p0 and p1 at both ends: the critical multiplier (index into the
   stored list, conjugates included) and its value, against the expected ones */
static PetscErrorCode ExpectEnds(const char *what, const ContinuationPoint *p0, const ContinuationPoint *p1,
                                 ContinuationPointType type, PetscInt ei0, PetscReal eg0, PetscInt ei1, PetscReal eg1)
{
  PetscReal g0, g1;
  PetscInt  i0, i1;

  PetscFunctionBeginUser;
  PetscCall(ContinuationTestFunction(p0, p1, p0, type, &g0, &i0));
  PetscCall(ContinuationTestFunction(p0, p1, p1, type, &g1, &i1));
  CHECK(i0 == ei0 && i1 == ei1 && PetscAbsReal(g0 - eg0) < 1e-12 && PetscAbsReal(g1 - eg1) < 1e-12,
        "%s: test function %g (multiplier %d) -> %g (%d), expected %g (%d) -> %g (%d)\n", what, (double)g0, (int)i0,
        (double)g1, (int)i1, (double)eg0, (int)ei0, (double)eg1, (int)ei1);
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  ContinuationPoint p0, p1;
  const PetscReal   a = 0.7; /* argument of the pair */

  PetscFunctionBeginUser;
  PetscCall(PetscInitialize(&argc, &argv, NULL, NULL));
  {
    const PetscReal z0[] = {0.9 * PetscCosReal(a), 0.9 * PetscSinReal(a), 0.5, 0, -0.3, 0};
    const PetscReal z1[] = {1.1 * PetscCosReal(a), 1.1 * PetscSinReal(a), 0.5, 0, -0.3, 0};
    Point(&p0, 3, z0);
    Point(&p1, 3, z1);
    PetscCall(Expect("pair |m| 0.9 -> 1.1", &p0, &p1, PETSC_FALSE, PETSC_FALSE, PETSC_FALSE, PETSC_FALSE, PETSC_TRUE));
    PetscCall(Expect("pair |m| 1.1 -> 0.9 (regaining stability)", &p1, &p0, PETSC_FALSE, PETSC_FALSE, PETSC_FALSE,
                     PETSC_FALSE, PETSC_TRUE));
    PetscCall(Expect("pair inside at both points", &p0, &p0, PETSC_FALSE, PETSC_FALSE, PETSC_FALSE, PETSC_FALSE,
                     PETSC_FALSE));
  }
  {
    const PetscReal z0[] = {0.95, 0, 0.2, 0.3}, z1[] = {1.05, 0, 0.2, 0.3};
    Point(&p0, 2, z0);
    Point(&p1, 2, z1);
    PetscCall(Expect("real 0.95 -> 1.05", &p0, &p1, PETSC_FALSE, PETSC_FALSE, PETSC_TRUE, PETSC_FALSE, PETSC_FALSE));
    PetscCall(Expect("real 0.95 -> 1.05 at a fold (the fold's own +1)", &p0, &p1, PETSC_TRUE, PETSC_TRUE, PETSC_FALSE,
                     PETSC_FALSE, PETSC_FALSE));
  }
  {
    const PetscReal z0[] = {-0.95, 0, 0.4, 0}, z1[] = {-1.05, 0, 0.4, 0};
    Point(&p0, 2, z0);
    Point(&p1, 2, z1);
    PetscCall(Expect("real -0.95 -> -1.05", &p0, &p1, PETSC_FALSE, PETSC_FALSE, PETSC_FALSE, PETSC_TRUE, PETSC_FALSE));
  }
  {
    const PetscReal z0[] = {1.2, 0.1, 0.3, 0}, z1[] = {1.3, 0, 1.1, 0, 0.3, 0};
    Point(&p0, 2, z0);
    Point(&p1, 3, z1);
    PetscCall(Expect("pair outside splits into two reals outside", &p0, &p1, PETSC_FALSE, PETSC_FALSE, PETSC_FALSE,
                     PETSC_FALSE, PETSC_FALSE));
  }
  {
    const PetscReal z0[] = {0.9, 0.1}, z1[] = {1.05, 0, 0.8, 0};
    Point(&p0, 1, z0);
    Point(&p1, 2, z1);
    PetscCall(Expect("pair inside splits, one real leaves through +1", &p0, &p1, PETSC_FALSE, PETSC_FALSE, PETSC_TRUE,
                     PETSC_FALSE, PETSC_FALSE));
  }
  { /* both in one step (the straight branch, N = 32, mu 2.25e5 -> 2.75e5): a real comes back in through +1 and a pair
       goes out */
    const PetscReal z0[] = {1.0205, 0, 0.5056, 0.6506, 0.0316, 0}, z1[] = {0.8171, 1.0720, 0.2182, 0.4083, 0.0005, 0};
    Point(&p0, 3, z0);
    Point(&p1, 3, z1);
    PetscCall(Expect("real in through +1 and a pair out, one step", &p0, &p1, PETSC_FALSE, PETSC_FALSE, PETSC_TRUE,
                     PETSC_FALSE, PETSC_TRUE));
    PetscCall(ExpectEnds("NS across the step: the largest pair", &p0, &p1, CONT_POINT_NS, 1,
                         PetscHypotReal(0.5056, 0.6506) - 1, 0, PetscHypotReal(0.8171, 1.0720) - 1));
  }
  { /* a second pair goes out while the first is far outside (same branch, mu 2.75e5 -> 3.36e5): the pair nearest the
       circle is the first at p0 (|m| 1.348) and the second at p1 (1.130), both outside; the crossing pair is the second
     */
    const PetscReal z0[] = {0.8171, 1.0720, 0.2182, 0.4083, 0.0005, 0},
                    z1[] = {1.2171, 1.4112, -0.7177, 0.8726, 0.0041, 0};
    Point(&p0, 3, z0);
    Point(&p1, 3, z1);
    PetscCall(Expect("a second pair out", &p0, &p1, PETSC_FALSE, PETSC_FALSE, PETSC_FALSE, PETSC_FALSE, PETSC_TRUE));
    PetscCall(ExpectEnds("NS, second pair out", &p0, &p1, CONT_POINT_NS, 2, PetscHypotReal(0.2182, 0.4083) - 1, 2,
                         PetscHypotReal(-0.7177, 0.8726) - 1));
  }
  { /* a pair outside splits into two reals and one comes in through +1: BP; the counts suggest NS as well, but no
       pair is left at p1, so the locator has nothing to locate */
    const PetscReal z0[] = {1.2, 0.1, 0.3, 0}, z1[] = {1.3, 0, 0.9, 0, 0.3, 0};
    PetscReal       g;
    PetscInt        i;
    Point(&p0, 2, z0);
    Point(&p1, 3, z1);
    PetscCall(Expect("pair outside splits, one real comes in through +1", &p0, &p1, PETSC_FALSE, PETSC_FALSE,
                     PETSC_TRUE, PETSC_FALSE, PETSC_TRUE));
    PetscCall(ContinuationTestFunction(&p0, &p1, &p1, CONT_POINT_NS, &g, &i));
    CHECK(i == -1, "NS test function at a point without complex pairs: multiplier %d, expected none\n", (int)i);
  }
  { /* a real crosses +1 while another stays just beyond it: the real nearest +1 is 1.03 at p0 and 1.025 at p1 (the same
       sign); the crossing one is the second largest real, 0.95 -> 1.025 */
    const PetscReal z0[] = {1.03, 0, 0.95, 0, 0.2, 0.3}, z1[] = {1.04, 0, 1.025, 0, 0.2, 0.3};
    Point(&p0, 3, z0);
    Point(&p1, 3, z1);
    PetscCall(Expect("a second real out through +1", &p0, &p1, PETSC_FALSE, PETSC_FALSE, PETSC_TRUE, PETSC_FALSE,
                     PETSC_FALSE));
    PetscCall(ExpectEnds("BP, second real out", &p0, &p1, CONT_POINT_BP, 1, -0.05, 1, 0.025));
  }
  { /* ContinuationStepResolved: one event per step, or the step is halved */
    struct {
      const char *what;
      PetscInt    n0, n1;
      PetscReal   z0[8], z1[8];
      PetscBool   one;
    } cs[] = {
        {"nothing changes", 2, 2, {0.5, 0, 0.2, 0.3}, {0.6, 0, 0.2, 0.35}, PETSC_TRUE},
        {"one real out through +1", 2, 2, {0.95, 0, 0.2, 0.3}, {1.05, 0, 0.2, 0.3}, PETSC_TRUE},
        {"one real out through -1", 2, 2, {-0.95, 0, 0.2, 0.3}, {-1.05, 0, 0.2, 0.3}, PETSC_TRUE},
        {"a pair out", 2, 2, {0.5, 0, 0.6, 0.7}, {0.5, 0, 0.7, 0.8}, PETSC_TRUE},
        {"a pair outside splits into two reals outside",
         2,
         3,
         {1.2, 0.1, 0.3, 0},
         {1.3, 0, 1.1, 0, 0.3, 0},
         PETSC_TRUE},
        {"a real in and a pair out (N = 32 straight branch)",
         3,
         3,
         {1.0205, 0, 0.5056, 0.6506, 0.0316, 0},
         {0.8171, 1.0720, 0.2182, 0.4083, 0.0005, 0},
         PETSC_FALSE},
        {"a pair splits outside and another goes out (N = 64 straight branch)",
         2,
         3,
         {2.7939, 0.3978, -0.1784, 0.6327},
         {22.429, 0, -2.9454, 2.6594, 1.947, 0},
         PETSC_FALSE},
        {"two reals out through +1", 2, 2, {0.95, 0, 0.9, 0}, {1.05, 0, 1.02, 0}, PETSC_FALSE},
    };
    for (size_t k = 0; k < sizeof(cs) / sizeof(cs[0]); k++) {
      PetscBool one;
      Point(&p0, cs[k].n0, cs[k].z0);
      Point(&p1, cs[k].n1, cs[k].z1);
      PetscCall(ContinuationStepResolved(&p0, &p1, &one));
      CHECK(one == cs[k].one, "ContinuationStepResolved, %s: %s, expected %s\n", cs[k].what, one ? "one event" : "more",
            cs[k].one ? "one event" : "more");
    }
  }
  PetscCall(Expect("no multipliers, fold", NULL, NULL, PETSC_TRUE, PETSC_TRUE, PETSC_FALSE, PETSC_FALSE, PETSC_FALSE));
  PetscCall(
      Expect("no multipliers, no fold", NULL, NULL, PETSC_FALSE, PETSC_FALSE, PETSC_FALSE, PETSC_FALSE, PETSC_FALSE));
  if (failures) PetscCall(PetscPrintf(PETSC_COMM_SELF, "test_crossings: %" PetscInt_FMT " failures\n", failures));
  else PetscCall(PetscPrintf(PETSC_COMM_SELF, "test_crossings: all checks passed\n"));
  PetscCall(PetscFinalize());
  return failures ? 1 : 0;
}

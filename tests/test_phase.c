/* test_phase: the phase classifier on synthetic stroboscopic sequences, one per phase, plus the edges of every
   threshold (just below and just above), swimming, option checks and bad input. Each case builds kappa at
   n m + 1 snapshots from fixed shapes (sines) and a deterministic pseudo-random generator (no rand()). */
#include <phase.h>
#include "check.h"

#define NC 30 /* curvature values: N = 32 beads, ds = 1/31 */
#define PHASE_TEST_REPEAT_DEFAULT 2e-2

typedef struct {
  PetscInt   n, m;
  PetscReal *k, *cen, *ang;
} Seq;

static PetscErrorCode SeqCreate(PetscInt n, PetscInt m, Seq *s)
{
  PetscFunctionBeginUser;
  s->n = n;
  s->m = m;
  PetscCall(PetscCalloc3((n * m + 1) * NC, &s->k, (n * m + 1) * 3, &s->cen, n * m + 1, &s->ang));
  PetscFunctionReturn(0);
}

static PetscErrorCode SeqDestroy(Seq *s)
{
  PetscFunctionBeginUser;
  PetscCall(PetscFree3(s->k, s->cen, s->ang));
  PetscFunctionReturn(0);
}

/* |sin(q pi s)|_2 = 1/sqrt(2) in the continuum; the discrete norm is what the classifier uses, so scale by it */
static PetscReal Norm(const PetscReal x[])
{
  PetscReal t = 0;
  for (PetscInt i = 0; i < NC; i++) t += x[i] * x[i];
  return PetscSqrtReal(t / (NC + 1));
}

/* unit-norm mode q: sin(q pi s_i), s_i = (i + 1)/(NC + 1) */
static void Mode(PetscInt q, PetscReal amp, PetscReal x[])
{
  PetscReal t = 0;
  for (PetscInt i = 0; i < NC; i++) x[i] = PetscSinReal(q * PETSC_PI * (i + 1) / (NC + 1));
  for (PetscInt i = 0; i < NC; i++) t += x[i] * x[i];
  t = PetscSqrtReal(t / (NC + 1));
  for (PetscInt i = 0; i < NC; i++) x[i] *= amp / t;
}

static PetscReal Lcg(unsigned long long *state) /* uniform in [-1, 1) */
{
  *state = *state * 6364136223846793005ULL + 1442695040888963407ULL;
  return (PetscReal)((*state >> 11) * (1.0 / 9007199254740992.0)) * 2 - 1;
}

/* a random shape of norm amp: a random combination of modes 1..8 */
static void RandomShape(unsigned long long *st, PetscReal amp, PetscReal x[])
{
  PetscReal y[NC], t;
  for (PetscInt i = 0; i < NC; i++) x[i] = 0;
  for (PetscInt q = 1; q <= 8; q++) {
    const PetscReal c = Lcg(st);
    Mode(q, 1, y);
    for (PetscInt i = 0; i < NC; i++) x[i] += c * y[i];
  }
  t = Norm(x);
  for (PetscInt i = 0; i < NC; i++) x[i] *= amp / t;
}

/* snapshot j = k m + s gets shape(phase s) of period k: base B_s = amp * (mode 2 + 0.3 * s/m mode 3) */
static void Base(PetscInt s, PetscInt m, PetscReal amp, PetscReal x[])
{
  PetscReal a[NC], b[NC];
  Mode(2, amp, a);
  Mode(3, amp, b);
  for (PetscInt i = 0; i < NC; i++) x[i] = a[i] + 0.3 * ((PetscReal)s / m) * b[i];
}

static PetscErrorCode Classify(Phase ph, const Seq *s, PhaseResult *r)
{
  PetscFunctionBeginUser;
  PetscCall(PhaseClassify(ph, s->n, s->m, NC, s->k, s->cen, s->ang, r));
  PetscFunctionReturn(0);
}

#define EXPECT(r, want, what)                                                                                          \
  CHECK((r).phase == (want),                                                                                           \
        "%s: phase %s, expected %s (period %" PetscInt_FMT ", ret1 %.3e ret2 %.3e between %.3e complex %" PetscInt_FMT \
        ")\n",                                                                                                         \
        what, PhaseTypes[(r).phase], PhaseTypes[want], (r).period, (double)(r).ret[0], (double)(r).ret[1],             \
        (double)(r).between, (r).complex_periods)

/* periodic state of amplitude amp at every phase, with a period-to-period perturbation eps * (-1)^k * mode 5 at phase 0
   (relative return error p = 1: 2 eps / amp exactly on the discrete norm... up to the cross term, checked below) */
static PetscErrorCode FillPeriodic(Seq *s, PetscReal amp, PetscReal eps, PetscReal between)
{
  PetscReal c[NC], e[NC];

  PetscFunctionBeginUser;
  Mode(5, 1, c);
  Mode(7, 1, e);
  for (PetscInt j = 0; j <= s->n * s->m; j++) {
    const PetscInt k = j / s->m, ph = j % s->m;
    Base(ph, s->m, amp, &s->k[j * NC]);
    if (!ph)
      for (PetscInt i = 0; i < NC; i++) s->k[j * NC + i] += eps * (k % 2 ? 1 : -1) * c[i];
    else
      for (PetscInt i = 0; i < NC; i++) s->k[j * NC + i] += between * (k % 2 ? 1 : -1) * e[i];
  }
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  Phase       ph;
  Seq         s;
  PhaseResult r;
  PetscReal   x[NC];
  unsigned long long st = 12345;

  PetscFunctionBeginUser;
  PetscCall(PetscInitialize(&argc, &argv, NULL, NULL));
  PetscCall(PhaseCreate(PETSC_COMM_SELF, &ph));
  PetscCall(PhaseSetFromOptions(ph));
  {
    PetscReal t[5];
    const PetscReal doc[5] = {0.1, PHASE_TEST_REPEAT_DEFAULT, 0.1, 0.1, 1e-6}; /* the defaults docs/options.md states */
    PetscCall(PhaseGetTolerances(ph, &t[0], &t[1], &t[2], &t[3], &t[4]));
    for (PetscInt i = 0; i < 5; i++)
      CHECK(t[i] == doc[i], "default tolerance %" PetscInt_FMT ": %g, documented %g\n", i, (double)t[i],
            (double)doc[i]);
  }
  /* the edge cases below are built around repeat_tol 1e-2 whatever the default (the rest are the defaults) */
  PetscCall(PhaseSetTolerances(ph, 0.1, 1e-2, 0.1, 0.1, 1e-6));

  /* straight: a decaying perturbation, norm 0.03 * 0.9^k; and a constant shape just below / above 0.1 */
  PetscCall(SeqCreate(20, 4, &s));
  for (PetscInt j = 0; j <= 80; j++) Mode(2, 0.03 * PetscPowReal(0.9, j / 4.0), &s.k[j * NC]);
  PetscCall(Classify(ph, &s, &r));
  EXPECT(r, PHASE_STRAIGHT, "decaying perturbation");
  CHECK(!r.swimming, "straight: never swimming\n");
  for (PetscInt j = 0; j <= 80; j++) Mode(2, 0.099, &s.k[j * NC]);
  PetscCall(Classify(ph, &s, &r));
  EXPECT(r, PHASE_STRAIGHT, "constant |kappa| = 0.099 (straight_tol 0.1)");
  for (PetscInt j = 0; j <= 80; j++) Mode(2, 0.101, &s.k[j * NC]);
  PetscCall(Classify(ph, &s, &r));
  EXPECT(r, PHASE_PERIODIC_BUCKLING, "constant |kappa| = 0.101 (straight_tol 0.1)");
  CHECK(PetscAbsReal(r.amplitude - 0.101) < 1e-12, "amplitude %.15g, expected 0.101 (1e-12)\n", (double)r.amplitude);
  /* a state that buckled before the window and straightened: straight is judged on the window only */
  for (PetscInt j = 0; j <= 80; j++) Mode(2, j < 40 ? 5.0 : 0.01, &s.k[j * NC]);
  PetscCall(Classify(ph, &s, &r));
  EXPECT(r, PHASE_STRAIGHT, "buckled early, straight in the window");
  PetscCall(SeqDestroy(&s));

  /* periodic buckling after a 3-period growth of a fixed shape; the growth does not count as complex */
  PetscCall(SeqCreate(20, 4, &s));
  PetscCall(FillPeriodic(&s, 5, 0, 0));
  for (PetscInt j = 0; j < 12; j++)
    for (PetscInt i = 0; i < NC; i++) s.k[j * NC + i] *= PetscPowReal(10, (j - 12) / 4.0);
  PetscCall(Classify(ph, &s, &r));
  EXPECT(r, PHASE_PERIODIC_BUCKLING, "periodic after growth");
  CHECK(r.period == 1 && r.ret[0] < 1e-14 && r.between < 1e-14,
        "periodic: period %" PetscInt_FMT " (1), ret1 %.2e, between %.2e (both < 1e-14)\n", r.period, (double)r.ret[0],
        (double)r.between);
  CHECK(r.complex_periods == 0, "periodic after growth: %" PetscInt_FMT " complex periods, expected 0\n",
        r.complex_periods);
  /* repeat_tol edge: a +-eps mode-5 alternation at phase 0 gives ret1 = 2 eps / s exactly (orthogonal modes), s the
     largest |kappa| of the period: here the phase-3 snapshot B_3 (|B_3| > |B_0 + eps c| = (|B_0|^2 + eps^2)^(1/2)) */
  {
    const PetscReal amp = 5, target[2] = {0.0099, 0.0101};
    for (PetscInt t = 0; t < 2; t++) {
      PetscReal eps, nb;
      Base(3, 4, amp, x);
      nb  = Norm(x);
      eps = target[t] * nb / 2;
      PetscCall(FillPeriodic(&s, amp, eps, 0));
      PetscCall(Classify(ph, &s, &r));
      CHECK(PetscAbsReal(r.ret[0] - target[t]) < 1e-6 * target[t], "constructed ret1 %.10f, expected %.10f\n",
            (double)r.ret[0], (double)target[t]);
      EXPECT(r, t ? PHASE_TWO_PERIOD : PHASE_PERIODIC_BUCKLING,
             t ? "ret1 = 0.0101 (repeat_tol 0.01; ret2 = 0)" : "ret1 = 0.0099 (repeat_tol 0.01)");
    }
  }
  /* between_tol edge: phase 0 repeats exactly, the in-between snapshots alternate (Fig. 2 D when large) */
  {
    const PetscReal amp = 5, target[2] = {0.099, 0.101};
    for (PetscInt t = 0; t < 2; t++) {
      PetscReal b, nb;
      Base(3, 4, amp, x);
      nb = Norm(
          x); /* the scale is the period's largest |kappa|: |B_3 + b e| = (|B_3|^2 + b^2)^(1/2) (e unit, orthogonal) */
      b  = target[t] * nb / PetscSqrtReal(4 - target[t] * target[t]);
      PetscCall(FillPeriodic(&s, amp, 0, b));
      PetscCall(Classify(ph, &s, &r));
      CHECK(PetscAbsReal(r.between - target[t]) < 1e-6 * target[t], "constructed between error %.10f, expected %.10f\n",
            (double)r.between, (double)target[t]);
      EXPECT(r, t ? PHASE_COMPLEX : PHASE_PERIODIC_BUCKLING,
             t ? "in-between 0.101 (between_tol 0.1)" : "in-between 0.099 (between_tol 0.1)");
    }
  }
  PetscCall(SeqDestroy(&s));

  /* two-period: mirror images alternate, kappa -> -kappa at every phase */
  PetscCall(SeqCreate(20, 4, &s));
  PetscCall(FillPeriodic(&s, 5, 0, 0));
  for (PetscInt j = 0; j <= 80; j++)
    if ((j / 4) % 2)
      for (PetscInt i = 0; i < NC; i++) s.k[j * NC + i] = -s.k[j * NC + i];
  PetscCall(Classify(ph, &s, &r));
  EXPECT(r, PHASE_TWO_PERIOD, "mirror 2-cycle");
  {
    PetscReal n0, n3; /* ret1 = |2 B_0| / (the period's largest |kappa|, |B_3|) */
    Base(0, 4, 5, x);
    n0 = Norm(x);
    Base(3, 4, 5, x);
    n3 = Norm(x);
    CHECK(r.period == 2 && r.mirror < 1e-14 && PetscAbsReal(r.ret[0] - 2 * n0 / n3) < 1e-12,
          "mirror 2-cycle: period %" PetscInt_FMT " (2), mirror error %.2e (< 1e-14), ret1 %.15g (%.15g)\n", r.period,
          (double)r.mirror, (double)r.ret[0], (double)(2 * n0 / n3));
  }
  CHECK(r.complex_periods == 0, "mirror 2-cycle: %" PetscInt_FMT " complex periods (sign-insensitive: 0)\n",
        r.complex_periods);
  /* two unrelated shapes alternating: also two-period, not mirror */
  for (PetscInt j = 0; j <= 80; j++) Mode((j / 4) % 2 ? 3 : 2, 4, &s.k[j * NC]);
  PetscCall(Classify(ph, &s, &r));
  EXPECT(r, PHASE_TWO_PERIOD, "two shapes alternating");
  CHECK(r.mirror > 1, "two shapes alternating: mirror error %.3f (> 1)\n", (double)r.mirror);
  PetscCall(SeqDestroy(&s));

  /* complex: a new random shape every snapshot */
  PetscCall(SeqCreate(20, 4, &s));
  for (PetscInt j = 0; j <= 80; j++) RandomShape(&st, 5, &s.k[j * NC]);
  PetscCall(Classify(ph, &s, &r));
  EXPECT(r, PHASE_COMPLEX, "random shapes");
  CHECK(r.period == 0 && r.complex_window == r.window,
        "random shapes: period %" PetscInt_FMT " (0), %" PetscInt_FMT " complex periods in a window of %" PetscInt_FMT
        "\n",
        r.period, r.complex_window, r.window);

  /* complex transient: R random periods (from a near-straight start), then a fixed shape. Complex periods = R (periods
     2..R, and R + 1 that leaves the last random shape): R = 10 is complex transient, R = 9 periodic buckling */
  for (PetscInt R = 9; R <= 10; R++) {
    for (PetscInt j = 0; j <= 80; j++) {
      const PetscInt k = (j + 3) / 4; /* snapshots (k-1)m+1 .. km belong to period k */
      if (j == 0) Mode(2, 0.01, &s.k[0]);
      else if (k <= R) RandomShape(&st, 5, &s.k[j * NC]);
      else Base(j % 4, 4, 5, &s.k[j * NC]);
    }
    PetscCall(Classify(ph, &s, &r));
    CHECK(r.complex_periods == R,
          "R = %" PetscInt_FMT " random periods: %" PetscInt_FMT " complex periods, expected %" PetscInt_FMT "\n", R,
          r.complex_periods, R);
    EXPECT(r, R == 10 ? PHASE_COMPLEX_TRANSIENT : PHASE_PERIODIC_BUCKLING,
           R == 10 ? "10 complex periods then fixed (transient 10)" : "9 complex periods then fixed (transient 10)");
  }
  /* a 2-cycle after 12 random periods stays two-period (complex transient is a settled period 1 only); complex periods:
     2..12, then 13 and 14, whose previous shape of the same kind is still random */
  for (PetscInt j = 0; j <= 80; j++) {
    const PetscInt k = (j + 3) / 4;
    if (j == 0) Mode(2, 0.01, &s.k[0]);
    else if (k <= 12) RandomShape(&st, 5, &s.k[j * NC]);
    else Mode(k % 2 ? 3 : 2, 5, &s.k[j * NC]);
  }
  PetscCall(Classify(ph, &s, &r));
  EXPECT(r, PHASE_TWO_PERIOD, "2-cycle after 12 complex periods");
  CHECK(r.complex_periods == 13, "2-cycle after 12 random periods: %" PetscInt_FMT " complex periods, expected 13\n",
        r.complex_periods);
  /* Fig. 2 E at N = 256: after 12 random periods, period ends nearly straight (|kappa| 0.3) that differ by 5 % of their
     own norm from period to period, in-between shapes strongly buckled (|kappa| 5) that repeat exactly. Judged against
     the period's largest |kappa| the ends repeat (ret1 = 2 x 0.0075 / |B_3| = 2.9e-3): complex transient; judged on
     their own norm (5e-2 > repeat_tol) it would be complex */
  for (PetscInt j = 0; j <= 80; j++) {
    const PetscInt k = (j + 3) / 4;
    if (j == 0) Mode(2, 0.01, &s.k[0]);
    else if (k <= 12) RandomShape(&st, 5, &s.k[j * NC]);
    else if (j % 4) Base(j % 4, 4, 5, &s.k[j * NC]);
    else {
      PetscReal c[NC];
      Mode(2, 0.3, &s.k[j * NC]);
      Mode(5, 0.5 * 0.015 * (k % 2 ? 1 : -1), c);
      for (PetscInt i = 0; i < NC; i++) s.k[j * NC + i] += c[i];
    }
  }
  PetscCall(Classify(ph, &s, &r));
  {
    Base(3, 4, 5, x); /* the period's largest |kappa| */
    CHECK(PetscAbsReal(r.ret[0] - 0.015 / Norm(x)) < 1e-9,
          "nearly straight period ends: ret1 %.10f, expected 2 * 0.0075 / |B_3| = %.10f\n", (double)r.ret[0],
          (double)(0.015 / Norm(x)));
  }
  EXPECT(r, PHASE_COMPLEX_TRANSIENT,
         "buckled in-between shapes repeat, nearly straight ends differ by 5 % of their own norm (Fig. 2 E)");
  /* R random periods, then a shape that drifts slowly (normalised change 0.05 per period < shape_tol, ret1 0.05 >
     repeat_tol): complex after R = 12 (still drifting after a complex stage), unsettled after R = 5 */
  for (PetscInt R = 5; R <= 12; R += 7) {
    PetscReal a[NC], b[NC];
    const PetscReal th = 2 * PetscAsinReal(0.025);
    Mode(2, 1, a);
    Mode(4, 1, b);
    for (PetscInt j = 0; j <= 80; j++) {
      const PetscInt k = (j + 3) / 4;
      if (j == 0) Mode(2, 0.01, &s.k[0]);
      else if (k <= R) RandomShape(&st, 5, &s.k[j * NC]);
      else
        for (PetscInt i = 0; i < NC; i++)
          s.k[j * NC + i] = 5 * (PetscCosReal(j * th / 4) * a[i] + PetscSinReal(j * th / 4) * b[i]);
    }
    PetscCall(Classify(ph, &s, &r));
    CHECK(r.complex_periods == R && r.complex_window == 0 && r.period == 0,
          "R = %" PetscInt_FMT " then drift: complex %" PetscInt_FMT " (%" PetscInt_FMT "), in window %" PetscInt_FMT
          " (0), period %" PetscInt_FMT " (0)\n",
          R, r.complex_periods, R, r.complex_window, r.period);
    EXPECT(r, R == 12 ? PHASE_COMPLEX : PHASE_UNSETTLED,
           R == 12 ? "drifting after 12 complex periods" : "drifting after 5 complex periods");
  }
  PetscCall(SeqDestroy(&s));

  /* unsettled: a fixed shape growing 10 % per period (ret1 = 0.09, no shape change) */
  PetscCall(SeqCreate(20, 1, &s));
  for (PetscInt j = 0; j <= 20; j++) Mode(2, 0.5 * PetscPowReal(1.1, j), &s.k[j * NC]);
  PetscCall(Classify(ph, &s, &r));
  EXPECT(r, PHASE_UNSETTLED, "growing fixed shape");
  CHECK(r.complex_periods == 0 && PetscAbsReal(r.ret[0] - 0.1 / 1.1) < 1e-12,
        "growing: complex %" PetscInt_FMT " (0), ret1 %.15g (%.15g)\n", r.complex_periods, (double)r.ret[0],
        (double)(0.1 / 1.1));
  /* a sign-alternating growing mode (multiplier -1.1) is not complex either */
  for (PetscInt j = 0; j <= 20; j++) Mode(2, 0.5 * PetscPowReal(-1.1, j), &s.k[j * NC]);
  PetscCall(Classify(ph, &s, &r));
  EXPECT(r, PHASE_UNSETTLED, "sign-alternating growing shape");

  /* shape_tol edge: rotate the normalised shape by a fixed angle per period in the (mode 2, mode 4) plane; the
     normalised change is 2 sin(angle/2) against the previous shape (the one two back is farther) */
  {
    const PetscReal target[2] = {0.099, 0.101};
    PetscReal       a[NC], b[NC];
    Mode(2, 1, a);
    Mode(4, 1, b);
    for (PetscInt t = 0; t < 2; t++) {
      const PetscReal th = 2 * PetscAsinReal(target[t] / 2);
      for (PetscInt j = 0; j <= 20; j++)
        for (PetscInt i = 0; i < NC; i++)
          s.k[j * NC + i] = 5 * (PetscCosReal(j * th) * a[i] + PetscSinReal(j * th) * b[i]);
      PetscCall(Classify(ph, &s, &r));
      CHECK(t ? r.complex_periods == 20 : r.complex_periods == 0,
            "shape change %.3f per period: %" PetscInt_FMT " complex periods, expected %d\n", (double)target[t],
            r.complex_periods, t ? 20 : 0);
      EXPECT(r, t ? PHASE_COMPLEX : PHASE_UNSETTLED,
             t ? "shape change 0.101 per period (shape_tol 0.1)" : "shape change 0.099 per period (shape_tol 0.1)");
    }
  }
  PetscCall(SeqDestroy(&s));

  /* a 3-cycle: multi_period with max_period 4 (the default), complex with max_period 2 */
  PetscCall(SeqCreate(24, 2, &s));
  for (PetscInt j = 0; j <= 48; j++) Mode(2 + (j / 2) % 3, 4, &s.k[j * NC]);
  PetscCall(Classify(ph, &s, &r));
  EXPECT(r, PHASE_MULTI_PERIOD, "3-cycle, max_period 4 (default)");
  CHECK(r.period == 3, "3-cycle: period %" PetscInt_FMT ", expected 3\n", r.period);
  PetscCall(PhaseSetMaxPeriod(ph, 2));
  PetscCall(Classify(ph, &s, &r));
  EXPECT(r, PHASE_COMPLEX, "3-cycle, max_period 2");
  PetscCall(PhaseSetMaxPeriod(ph, 4));

  /* swimming: periodic shape, centroid moving 1e-3 L per period along x, bond 0 turning 0.01 rad per period; then a
     2-cycle turning by pi every two periods (the paper's rotated two-period state): pi/2 per period, not wrapped */
  PetscCall(FillPeriodic(&s, 5, 0, 0));
  for (PetscInt j = 0; j <= 48; j++) {
    s.cen[3 * j] = 1e-3 * j / 2.0;
    s.ang[j]     = 1.0 + 0.01 * j / 2.0 + 0.2 * PetscSinReal(PETSC_PI * j); /* in-period wobble, none at period ends */
  }
  PetscCall(Classify(ph, &s, &r));
  CHECK(r.swimming && PetscAbsReal(r.displacement - 1e-3) < 1e-14 && PetscAbsReal(r.rotation - 0.01) < 1e-13,
        "swimming: flag %d, displacement %.15g (1e-3), rotation %.15g (0.01)\n", (int)r.swimming,
        (double)r.displacement, (double)r.rotation);
  for (PetscInt j = 0; j <= 48; j++) {
    s.cen[3 * j] = 0;
    s.ang[j]     = PETSC_PI / 2 * j / 2.0;
    for (PetscInt i = 0; i < NC; i++) s.k[j * NC + i] = ((j / 2) % 2 ? -1 : 1) * (PetscReal)(i % 7);
  }
  PetscCall(Classify(ph, &s, &r));
  EXPECT(r, PHASE_TWO_PERIOD, "rotating mirror 2-cycle");
  CHECK(r.swimming && PetscAbsReal(r.rotation - PETSC_PI / 2) < 1e-12,
        "rotating 2-cycle: flag %d, rotation %.15g per period (pi/2)\n", (int)r.swimming, (double)r.rotation);
  for (PetscInt j = 0; j <= 48; j++) {
    s.cen[3 * j] = 0.3 + 1e-9 * ((j * 7) % 5);
    s.ang[j]     = 1.0;
  }
  PetscCall(Classify(ph, &s, &r));
  CHECK(!r.swimming && r.displacement < 1e-8, "not swimming: flag %d, displacement %.3e (< swim_tol 1e-6)\n",
        (int)r.swimming, (double)r.displacement);
  PetscCall(SeqDestroy(&s));

  /* window: the default is max(4, n/4) and never reaches back past the start */
  PetscCall(SeqCreate(40, 1, &s));
  for (PetscInt j = 0; j <= 40; j++) Mode(2, 3, &s.k[j * NC]);
  PetscCall(Classify(ph, &s, &r));
  CHECK(r.window == 10, "window of 40 periods: %" PetscInt_FMT ", expected 10\n", r.window);
  PetscCall(SeqDestroy(&s));
  PetscCall(SeqCreate(6, 1, &s));
  for (PetscInt j = 0; j <= 6; j++) Mode(2, 3, &s.k[j * NC]);
  PetscCall(Classify(ph, &s, &r));
  CHECK(r.window == 2, "window of 6 periods with max_period 4: %" PetscInt_FMT ", expected 2\n", r.window);
  /* a run shorter than max_period + 1 (a checkpoint): max_period is clipped to n - 1, here a 2-cycle seen in 3 periods
   */
  for (PetscInt j = 0; j <= 3; j++) Mode(j % 2 ? 3 : 2, 3, &s.k[j * NC]);
  PetscCall(PhaseClassify(ph, 3, 1, NC, s.k, NULL, NULL, &r));
  EXPECT(r, PHASE_TWO_PERIOD, "2-cycle in 3 periods (max_period clipped to 2)");
  CHECK(r.window == 1, "3 periods: window %" PetscInt_FMT ", expected 1\n", r.window);

  /* bad input: too few periods, a NaN, out-of-range settings; each must fail (error code, no crash) */
  {
    PetscErrorCode ierr;
    PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, NULL));
    ierr = PhaseClassify(ph, 1, 1, NC, s.k, NULL, NULL, &r);
    CHECK(ierr == PETSC_ERR_ARG_OUTOFRANGE, "1 period: error %d, expected %d\n", (int)ierr, PETSC_ERR_ARG_OUTOFRANGE);
    s.k[3 * NC + 5] = PETSC_INFINITY;
    ierr            = PhaseClassify(ph, 6, 1, NC, s.k, NULL, NULL, &r);
    CHECK(ierr == PETSC_ERR_FP, "non-finite curvature: error %d, expected %d\n", (int)ierr, PETSC_ERR_FP);
    ierr = PhaseSetTolerances(ph, 0.1, 1.5, 0.1, 0.1, 1e-6);
    CHECK(ierr == PETSC_ERR_ARG_OUTOFRANGE, "repeat_tol 1.5: error %d, expected %d\n", (int)ierr,
          PETSC_ERR_ARG_OUTOFRANGE);
    ierr = PhaseSetMaxPeriod(ph, 9);
    CHECK(ierr == PETSC_ERR_ARG_OUTOFRANGE, "max_period 9: error %d, expected %d\n", (int)ierr,
          PETSC_ERR_ARG_OUTOFRANGE);
    PetscCall(PetscPopErrorHandler());
  }
  PetscCall(SeqDestroy(&s));
  PetscCall(PhaseDestroy(&ph));

  /* the options reach the classifier: |kappa| = 0.15 is buckled by default, straight with -phase_straight_tol 0.2 */
  PetscCall(SeqCreate(8, 1, &s));
  for (PetscInt j = 0; j <= 8; j++) Mode(2, 0.15, &s.k[j * NC]);
  PetscCall(PetscOptionsSetValue(NULL, "-phase_straight_tol", "0.2"));
  PetscCall(PhaseCreate(PETSC_COMM_SELF, &ph));
  PetscCall(PhaseSetFromOptions(ph));
  PetscCall(Classify(ph, &s, &r));
  EXPECT(r, PHASE_STRAIGHT, "|kappa| 0.15 with -phase_straight_tol 0.2");
  PetscCall(PhaseDestroy(&ph));
  PetscCall(PetscOptionsClearValue(NULL, "-phase_straight_tol"));
  PetscCall(PhaseCreate(PETSC_COMM_SELF, &ph));
  PetscCall(PhaseSetFromOptions(ph));
  PetscCall(Classify(ph, &s, &r));
  EXPECT(r, PHASE_PERIODIC_BUCKLING, "|kappa| 0.15 with the default -phase_straight_tol 0.1");
  PetscCall(PhaseDestroy(&ph));
  PetscCall(SeqDestroy(&s));
  if (!failures) PetscCall(PetscPrintf(PETSC_COMM_SELF, "test_phase: all checks passed\n"));
  PetscCall(PetscFinalize());
  return failures ? 1 : 0;
}

/* Unit tests of the Floquet stability solve (Stability on top of Strobe/Orbit): (a) the straight orbit below
   buckling is stable, (b) SLEPc EPS and the dense monodromy matrix (LAPACK) agree on the leading multipliers,
   (c) an unstable orbit is flagged UNSTABLE. Each case runs in its own options database (PetscOptionsPush) and
   fails if one of its options went unused. Integrator rtol 1e-8 (loosened from 1e-10) to keep the run short. */
#include <filament.h>
#include <integrator.h>
#include <strobe.h>
#include <orbit.h>
#include <stability.h>
#include <private/program.h>

#include "check.h"

#define COMMON                                                                                                       \
  "-stab_dense 0 -stab_tangent 0 -orbit_space curvature -sigma 0.75 -K 16 -integ_ts_rtol 1e-8 -integ_ts_atol 1e-10 " \
  "-orbit_fd_h 1e-5 "

typedef struct {
  PetscOptions opt;
  ProgramMap   map; /* the programs' chain Filament -> Integrator -> Strobe (-orbit_* map options) */
  Filament     fil;
  Integrator   in;
  Strobe       s;
  Orbit        o;
  Stability    stab;
  OrbitInfo    info;
  PetscInt     m, p;
} Case;

/* Creates the objects, solves the orbit and (if it converged) its multipliers. */
static PetscErrorCode CaseSolve(const char *name, const char *opts, Case *c)
{
  PetscFunctionBeginUser;
  PetscCall(PetscMemzero(c, sizeof(*c)));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "--- %s: %s%s\n", name, COMMON, opts));
  PetscCall(CheckOptionsPush(COMMON, opts, &c->opt));
  c->p = 1;
  PetscCall(PetscOptionsGetInt(c->opt, NULL, "-p", &c->p, NULL));
  PetscCall(ProgramMapCreate(c->p, NULL, &c->map));
  c->fil = c->map.fil;
  c->in  = c->map.in;
  c->s   = c->map.strobe;
  PetscCall(StrobeGetSize(c->s, &c->m));
  PetscCall(OrbitCreate(c->s, &c->o));
  PetscCall(OrbitSetFromOptions(c->o));
  PetscCall(StabilityCreate(c->s, &c->stab));
  PetscCall(StabilitySetFromOptions(c->stab));
  PetscCall(OrbitSolve(c->o));
  PetscCall(OrbitGetInfo(c->o, &c->info));
  PetscCall(PetscPrintf(
      PETSC_COMM_SELF, "    orbit %s (%s), %d Newton, |x| %.4e, residual %.3e, minimal period %d, %.1f s\n",
      c->info.converged ? "converged" : "NOT converged", SNESConvergedReasons[c->info.reason], (int)c->info.newton,
      (double)c->info.xnorm, (double)c->info.residual, (int)c->info.minimal_period, (double)c->info.wall));
  CHECK(c->info.converged, "%s: the orbit did not converge (%s)\n", name, SNESConvergedReasons[c->info.reason]);
  if (c->info.converged) {
    Vec x;
    PetscCall(OrbitGetSolution(c->o, &x));
    PetscCall(StabilitySolve(c->stab, x));
  }
  PetscFunctionReturn(0);
}

static PetscErrorCode CaseDestroy(Case *c)
{
  PetscFunctionBeginUser;
  PetscCall(CheckOptionsUsed(c->opt));
  PetscCall(StabilityDestroy(&c->stab));
  PetscCall(OrbitDestroy(&c->o));
  PetscCall(ProgramMapDestroy(&c->map));
  PetscCall(CheckOptionsPop(&c->opt));
  PetscFunctionReturn(0);
}

/* StabilityView into a buffer (through a temporary file), echoed to stdout. */
static PetscErrorCode ViewText(Stability stab, const char *tag, char *buf, size_t len)
{
  PetscViewer v;
  char        path[PETSC_MAX_PATH_LEN];
  FILE       *fp;
  size_t      n;

  PetscFunctionBeginUser;
  PetscCall(PetscSNPrintf(path, sizeof(path), "test_stability_%s.txt", tag));
  PetscCall(PetscViewerASCIIOpen(PETSC_COMM_SELF, path, &v));
  PetscCall(StabilityView(stab, v));
  PetscCall(PetscViewerDestroy(&v));
  fp = fopen(path, "r");
  PetscCheck(fp, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "cannot read back %s", path);
  n      = fread(buf, 1, len - 1, fp);
  buf[n] = '\0';
  fclose(fp);
  (void)remove(path);
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "%s", buf));
  PetscFunctionReturn(0);
}

/* (a) The straight orbit at mu = 1e5 (below buckling), N = 24: no multiplier outside the unit circle, the leading
   modulus below 0.95 (a margin against a marginal result), and the report says STABLE. */
static PetscErrorCode TestStable(void)
{
  Case             c;
  PetscInt         k, nun = -1;
  const PetscReal *re, *im;
  PetscReal        lead = -1;
  char             text[8192];

  PetscFunctionBeginUser;
  PetscCall(
      CaseSolve("(a) straight orbit below buckling", "-N 24 -mu 1e5 -orbit_guess mode:2 -orbit_guess_amplitude 2", &c));
  if (c.info.converged) {
    PetscCall(StabilityGetMultipliers(c.stab, &k, &re, &im, NULL));
    PetscCall(StabilityGetUnstableCount(c.stab, &nun));
    if (k) lead = PetscHypotReal(re[0], im[0]);
    PetscCall(ViewText(c.stab, "a", text, sizeof(text)));
    PetscCall(
        PetscPrintf(PETSC_COMM_SELF,
                    "    |x| = %.2e: %d multipliers, %d unstable (expected 0), leading |m| = %.6f (must be < 0.95)\n",
                    (double)c.info.xnorm, (int)k, (int)nun, (double)lead));
    CHECK(c.info.xnorm < 1e-3, "(a) not the straight orbit: |x| = %g\n", (double)c.info.xnorm);
    CHECK(k >= 1, "(a) no multipliers computed\n");
    CHECK(nun == 0, "(a) %d unstable multipliers at the stable straight orbit\n", (int)nun);
    CHECK(lead > 0 && lead < 0.95, "(a) leading |m| = %g\n", (double)lead);
    CHECK(strstr(text, "0 multiplier(s) outside the unit circle: STABLE") != NULL,
          "(a) the report does not say STABLE\n");
  }
  PetscCall(CaseDestroy(&c));
  PetscFunctionReturn(0);
}

/* Distance from (a, b) to the nearest of k multipliers. */
static PetscReal Nearest(PetscReal a, PetscReal b, PetscInt k, const PetscReal *re, const PetscReal *im)
{
  PetscReal d = PETSC_MAX_REAL;
  for (PetscInt j = 0; j < k; j++) d = PetscMin(d, PetscHypotReal(a - re[j], b - im[j]));
  return d;
}

/* (b) EPS (default) against dense (-stab_dense) at one orbit, the buckled fixed point at N = 32, mu = 0.84e6
   (evolve:10): the leading 6 multipliers of each are found among the other's to 2e-3 of the leading modulus, and
   the unstable counts agree. The tolerance is not the derivative accuracy (the report's Richardson estimate,
   ~1e-6, printed) but that times the condition of the multipliers: D F^p v is additive only to ~1e-6 (a central
   difference), the curvature-space monodromy is far from normal, and a restarted Krylov-Schur combines many
   applications; measured: EPS and dense differ by ~5e-4 |m_0| on the leading real multiplier, and EPS's own
   recomputed relative residual is ~6e-5 although it converged to 1e-8. */
static PetscErrorCode TestEPSvsDense(void)
{
  Case             c;
  Stability        st[2];
  PetscInt         k[2], nun[2];
  const PetscReal *re[2], *im[2];
  PetscReal        lead = 0, worst = 0, tol = 2e-3;
  const PetscInt   ncmp = 6;
  char             text[8192];
  Vec              x;

  PetscFunctionBeginUser;
  PetscCall(CaseSolve("(b) SLEPc EPS vs dense monodromy", "-N 32 -mu 0.84e6 -orbit_guess evolve:10", &c));
  if (c.info.converged) {
    st[0] = c.stab;
    PetscCall(PetscOptionsSetValue(c.opt, "-stab_dense", "1"));
    PetscCall(StabilityCreate(c.s, &st[1]));
    PetscCall(StabilitySetFromOptions(st[1]));
    PetscCall(OrbitGetSolution(c.o, &x));
    PetscCall(StabilitySolve(st[1], x));
    for (PetscInt s = 0; s < 2; s++) {
      PetscCall(StabilityGetMultipliers(st[s], &k[s], &re[s], &im[s], NULL));
      PetscCall(StabilityGetUnstableCount(st[s], &nun[s]));
      PetscCall(ViewText(st[s], s ? "b_dense" : "b_eps", text, sizeof(text)));
    }
    lead = PetscHypotReal(re[1][0], im[1][0]);
    CHECK(k[0] >= ncmp, "(b) EPS returned %d multipliers, fewer than %d\n", (int)k[0], (int)ncmp);
    CHECK(k[1] == c.m, "(b) dense returned %d multipliers, not m = %d\n", (int)k[1], (int)c.m);
    for (PetscInt s = 0; s < 2; s++)
      for (PetscInt i = 0; i < PetscMin(ncmp, k[s]); i++) {
        const PetscReal d = Nearest(re[s][i], im[s][i], PetscMin(ncmp + 2, k[1 - s]), re[1 - s], im[1 - s]) / lead;
        worst             = PetscMax(worst, d);
        PetscCall(PetscPrintf(PETSC_COMM_SELF, "    %s %d: %+.8e %+.8ei, nearest %s multiplier at %.2e x |m_0|\n",
                              s ? "dense" : "EPS  ", (int)i, (double)re[s][i], (double)im[s][i], s ? "EPS" : "dense",
                              (double)d));
      }
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "    |x| = %.3e, leading |m| = %.6f; worst mismatch %.2e x |m_0| (tolerance %.0e); unstable "
                          "counts EPS %d, dense %d\n",
                          (double)c.info.xnorm, (double)lead, (double)worst, (double)tol, (int)nun[0], (int)nun[1]));
    CHECK(c.info.xnorm > 10, "(b) not the buckled orbit: |x| = %g\n", (double)c.info.xnorm);
    CHECK(worst <= tol, "(b) EPS and dense multipliers differ by %g of the leading modulus\n", (double)worst);
    CHECK(nun[0] == nun[1], "(b) unstable counts differ: EPS %d, dense %d\n", (int)nun[0], (int)nun[1]);
    { /* the dense monodromy from the map's tangent (one block of m directions) against the central differences'. At
         this loose integrator rtol and |x| = 82 the differences' own error is ~1e-4 (EPS and dense differ by 5e-4
         above), so 1e-4 of the leading modulus; tests/test_tangent.c checks the tangent to 3e-7 */
      Stability        tg;
      PetscInt         kt;
      const PetscReal *ret, *imt;
      PetscReal        wt = 0;
      PetscCall(PetscOptionsSetValue(c.opt, "-stab_tangent", "1"));
      PetscCall(StabilityCreate(c.s, &tg));
      PetscCall(StabilitySetFromOptions(tg));
      PetscCall(StabilitySolve(tg, x));
      PetscCall(StabilityGetMultipliers(tg, &kt, &ret, &imt, NULL));
      for (PetscInt i = 0; i < PetscMin(ncmp, kt); i++)
        wt = PetscMax(wt, Nearest(ret[i], imt[i], PetscMin(ncmp + 2, k[1]), re[1], im[1]) / lead);
      PetscCall(PetscPrintf(PETSC_COMM_SELF,
                            "    dense on the tangent against dense on central differences: worst mismatch %.2e x "
                            "|m_0| (tolerance 1e-4)\n",
                            (double)wt));
      CHECK(kt == c.m && wt <= 1e-4,
            "(b) the tangent's multipliers differ from the central differences' by %g of the leading modulus\n",
            (double)wt);
      PetscCall(StabilityDestroy(&tg));
    }
    PetscCall(StabilityDestroy(&st[1]));
  }
  PetscCall(CaseDestroy(&c));
  PetscFunctionReturn(0);
}

/* (c) An unstable orbit: the period-2 orbit at N = 32, mu = 1.2e6, sigma = 0.75 (evolve:20) has a real multiplier
   ~1.48. Checks: at least one unstable multiplier, the leading modulus above 1.1, the report says UNSTABLE.
   (The straight orbit above buckling is not used: at mu = 0.84e6 its leading multiplier is so large that the
   integration error of the straight state, |F(0)| = 0.7 (1/L) at rtol 1e-8, already leaves the linear regime.) */
static PetscErrorCode TestUnstable(void)
{
  Case             c;
  PetscInt         k = 0, nun = -1;
  const PetscReal *re, *im;
  PetscReal        lead = -1;
  char             text[8192];

  PetscFunctionBeginUser;
  PetscCall(CaseSolve("(c) unstable period-2 orbit", "-N 32 -mu 1.2e6 -p 2 -orbit_guess evolve:20", &c));
  if (c.info.converged) {
    PetscCall(StabilityGetMultipliers(c.stab, &k, &re, &im, NULL));
    PetscCall(StabilityGetUnstableCount(c.stab, &nun));
    if (k) lead = PetscHypotReal(re[0], im[0]);
    PetscCall(ViewText(c.stab, "c", text, sizeof(text)));
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "    %d multipliers, %d unstable (must be >= 1), leading |m| = %.6f (must be > 1.1)\n",
                          (int)k, (int)nun, (double)lead));
    CHECK(c.info.minimal_period == 2, "(c) minimal period %d, expected 2\n", (int)c.info.minimal_period);
    CHECK(nun >= 1, "(c) no unstable multiplier reported\n");
    CHECK(lead > 1.1, "(c) leading |m| = %g\n", (double)lead);
    CHECK(strstr(text, "UNSTABLE") != NULL, "(c) the report does not say UNSTABLE\n");
  }
  PetscCall(CaseDestroy(&c));
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  PetscLogDouble t0, t1;
  char           only[64] = "abc";

  PetscFunctionBeginUser;
  PetscCall(SlepcInitialize(&argc, &argv, NULL, NULL));
  PetscCall(PetscOptionsGetString(NULL, NULL, "-only", only, sizeof(only), NULL)); /* e.g. -only ab */
  PetscCall(PetscTime(&t0));
  if (strchr(only, 'a')) PetscCall(TestStable());
  if (strchr(only, 'b')) PetscCall(TestEPSvsDense());
  if (strchr(only, 'c')) PetscCall(TestUnstable());
  PetscCall(PetscTime(&t1));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "%s: %d failures (%.1f s)\n", failures ? "FAILED" : "OK", (int)failures,
                        (double)(t1 - t0)));
  PetscCall(SlepcFinalize());
  return failures ? 1 : 0;
}

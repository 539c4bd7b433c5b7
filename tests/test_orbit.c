/* Unit tests of the orbit solver (Filament, Integrator, Strobe, Orbit; docs/model.md, the stroboscopic map):
   (a) the straight orbit from a bent guess below buckling, (b) quadratic Newton convergence to a buckled fixed
   point, (c) a genuine period-2 orbit confirmed by re-integrating it outside the solver, (d) the frozen-step
   derivative D F^p v against central differences of the frozen map (error ~ e^2), (e) curvature and shape
   unknowns agree on the straight orbit, (f) deflation finds a second, distinct orbit (mu 2e5) from the same guess, (g)
   a GMRES breakdown (injected) ends with its reason and the best iterate, (h) the composed map (StrobeSetLegs) is the
   one-period map applied twice, with its frozen replay and derivative. Each case runs in its own options database
   (PetscOptionsPush), and fails if one of its options went unused. Integrator tolerances are loosened to rtol 1e-8 (the
   default is 1e-10) to keep the run short. */
#include <filament.h>
#include <integrator.h>
#include <strobe.h>
#include <orbit.h>
#include <private/program.h>

#include "check.h"

/* Common to every case: loosened integrator, explicit derivative step (the library default may change). */
#define COMMON "-orbit_space curvature -sigma 0.75 -K 16 -integ_ts_rtol 1e-9 -integ_ts_atol 1e-11 -orbit_fd_h 1e-5 "

typedef struct {
  PetscOptions opt;
  ProgramMap   map; /* the programs' chain Filament -> Integrator -> Strobe (-orbit_* map options) */
  Filament     fil;
  Integrator   in;
  Strobe       s;
  Orbit        o;
  PetscInt     m, n, N, p;
  PetscReal    T;
} Case;

static PetscErrorCode CaseCreate(const char *name, const char *opts, Case *c)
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
  PetscCall(FilamentGetBeads(c->fil, &c->N, NULL));
  PetscCall(FilamentGetStateSize(c->fil, &c->n));
  PetscCall(FilamentGetPeriod(c->fil, &c->T));
  PetscCall(StrobeGetSize(c->s, &c->m));
  PetscCall(OrbitCreate(c->s, &c->o));
  PetscCall(OrbitSetFromOptions(c->o));
  PetscFunctionReturn(0);
}

static PetscErrorCode CaseDestroy(Case *c)
{
  PetscFunctionBeginUser;
  PetscCall(CheckOptionsUsed(c->opt));
  PetscCall(OrbitDestroy(&c->o));
  PetscCall(ProgramMapDestroy(&c->map));
  PetscCall(CheckOptionsPop(&c->opt));
  PetscFunctionReturn(0);
}

static PetscReal Norm2(PetscInt m, const PetscReal *a)
{
  PetscReal s = 0;
  for (PetscInt k = 0; k < m; k++) s += a[k] * a[k];
  return PetscSqrtReal(s);
}

static PetscReal Dist2(PetscInt m, const PetscReal *a, const PetscReal *b)
{
  PetscReal s = 0;
  for (PetscInt k = 0; k < m; k++) s += (a[k] - b[k]) * (a[k] - b[k]);
  return PetscSqrtReal(s);
}

static PetscReal DistInf(PetscInt m, const PetscReal *a, const PetscReal *b)
{
  PetscReal s = 0;
  for (PetscInt k = 0; k < m; k++) s = PetscMax(s, PetscAbsReal(a[k] - b[k]));
  return s;
}

static PetscErrorCode GetX(Orbit o, PetscInt m, PetscReal x[])
{
  Vec                X;
  const PetscScalar *a;

  PetscFunctionBeginUser;
  PetscCall(OrbitGetSolution(o, &X));
  PetscCall(VecGetArrayRead(X, &a));
  PetscCall(PetscArraycpy(x, a, m));
  PetscCall(VecRestoreArrayRead(X, &a));
  PetscFunctionReturn(0);
}

static PetscErrorCode PrintInfo(const OrbitInfo *info)
{
  PetscFunctionBeginUser;
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "    %s (%s), %d Newton, %d GMRES, %d maps; |x| %.4e, residual %.3e (relative %.3e), minimal "
                        "period %d, rotation %.3e rad, %.1f s\n",
                        info->converged ? "converged" : "NOT converged", SNESConvergedReasons[info->reason],
                        (int)info->newton, (int)info->gmres, (int)info->maps, (double)info->xnorm,
                        (double)info->residual, (double)(info->residual / PetscMax(info->xnorm, PETSC_SMALL)),
                        (int)info->minimal_period, (double)info->rotation, (double)info->wall));
  PetscFunctionReturn(0);
}

/* (a) Below buckling (mu = 1e5) the straight filament is the orbit: Newton from a bent mode-2 guess must land on
   kappa = 0. Tolerances: |x| < 1e-6 (1/L) and the re-evaluated residual below the absolute tolerance. This case
   runs at rtol 1e-10, atol 1e-12 (tighter than the default): a Rosenbrock step keeps a straight chain
   straight only up to its local error (the straight states are a curved manifold, not a linear subspace), so
   |F(0)| ~ 2e-5 at rtol 1e-8 and ~1e-7 at 1e-10, and the numerical straight orbit sits at |x| ~ |F(0)|/(1 - m_0). */
static PetscErrorCode TestStraight(void)
{
  Case      c;
  OrbitInfo info;
  PetscReal *x, *y, x0, f0, atol;

  PetscFunctionBeginUser;
  PetscCall(CaseCreate(
      "(a) straight orbit, mu 1e5, bent guess",
      "-N 32 -mu 1e5 -orbit_guess mode:2 -orbit_guess_amplitude 2 -integ_ts_rtol 1e-10 -integ_ts_atol 1e-12", &c));
  PetscCall(PetscMalloc2(c.m, &x, c.m, &y));
  PetscCall(GetX(c.o, c.m, x));
  x0 = Norm2(c.m, x);
  PetscCall(PetscArrayzero(x, c.m));
  PetscCall(StrobeApply(c.s, x, y));
  f0 = Norm2(c.m, y);
  atol = 1e-10 * c.m; /* the library's default -orbit_atol */
  PetscCall(OrbitSolve(c.o));
  PetscCall(OrbitGetInfo(c.o, &info));
  PetscCall(PrintInfo(&info));
  PetscCall(PetscPrintf(
      PETSC_COMM_SELF,
      "    guess |x0| = %.3e -> |x| = %.3e (tolerance 1e-6), residual %.3e (tolerance atol %.1e); |F(0)| = %.2e\n",
      (double)x0, (double)info.xnorm, (double)info.residual, (double)atol, (double)f0));
  CHECK(x0 > 1, "(a) the guess is not bent: |x0| = %g\n", (double)x0);
  CHECK(info.converged, "(a) Newton did not converge: %s\n", SNESConvergedReasons[info.reason]);
  CHECK(info.xnorm < 1e-6, "(a) the solution is not straight: |x| = %g\n", (double)info.xnorm);
  CHECK(info.residual <= atol, "(a) residual %g above atol %g\n", (double)info.residual, (double)atol);
  CHECK(info.minimal_period == 1, "(a) minimal period %d, expected 1\n", (int)info.minimal_period);
  PetscCall(PetscFree2(x, y));
  PetscCall(CaseDestroy(&c));
  PetscFunctionReturn(0);
}

/* (b) Buckled fixed point at mu = 0.84e6, N = 32: Newton converges quadratically. In relative residuals
   e_k = |F(x_k) - x_k|/|x*| (x* the solution): e_{k+1} <= C e_k^2 with C = 10, checked at every Newton step
   where the claim says something (C e_k <= 0.5: the bound is at least twice as strong as e_{k+1} <= e_k) and can be
   resolved (C e_k^2 above the noise floor of the map, 10 rtol_integ = 1e-9); at least two such steps. One map
   accuracy throughout (-orbit_adapt_tol 0), so that the floor is that of every step; history entries that start a new
   SNESSolve (0 linear iterations: stages of map accuracy) would not be steps. Final |N|/|x| <= 1e-8. (With the
   stages and rtol 1e-9, the corotating frame's first stage lands so close that one step is left to test.) Both with
   frozen differences and with the map's tangent (-orbit_jacobian tangent). */
static PetscErrorCode TestQuadratic(const char *jacobian)
{
  Case       c;
  OrbitInfo  info;
  SNES       snes;
  PetscReal *h, floor_ = 1e-9, Cq = 10;
  PetscInt  *hits, nh, tested = 0;
  char       opts[256];

  PetscFunctionBeginUser;
  PetscCall(PetscSNPrintf(opts, sizeof(opts),
                          "-N 32 -mu 0.84e6 -orbit_guess evolve:10 -orbit_adapt_tol 0 -integ_ts_rtol 1e-10 "
                          "-integ_ts_atol 1e-12 -orbit_jacobian %s",
                          jacobian));
  PetscCall(CaseCreate("(b) buckled fixed point, quadratic convergence", opts, &c));
  PetscCall(OrbitSolve(c.o));
  PetscCall(OrbitGetInfo(c.o, &info));
  PetscCall(PrintInfo(&info));
  PetscCall(OrbitGetSNES(c.o, &snes));
  PetscCall(SNESGetConvergenceHistory(snes, &h, &hits, &nh));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "    relative history e_k:"));
  for (PetscInt k = 0; k < nh; k++) PetscCall(PetscPrintf(PETSC_COMM_SELF, " %.3e", (double)(h[k] / info.xnorm)));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "\n    C = %g, noise floor %.0e\n", (double)Cq, (double)floor_));
  for (PetscInt k = 0; k + 1 < nh; k++) {
    const PetscReal ek = h[k] / info.xnorm, ek1 = h[k + 1] / info.xnorm, q = ek1 / (ek * ek);
    const PetscBool restart    = (PetscBool)(hits[k + 1] == 0);
    const PetscBool meaningful = (PetscBool)(!restart && Cq * ek <= 0.5 && Cq * ek * ek > floor_);
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "    step %d: e_{k+1}/e_k^2 = %.3e%s\n", (int)k, (double)q,
                          restart ? "  (a new SNESSolve starts: not a step)" : (meaningful ? "  (tested)" : "")));
    if (meaningful) {
      tested++;
      CHECK(ek1 <= Cq * ek * ek, "(b) step %d not quadratic: e_k %g e_k+1 %g > %g e_k^2\n", (int)k, (double)ek,
            (double)ek1, (double)Cq);
    }
  }
  CHECK(info.converged, "(b) Newton did not converge: %s\n", SNESConvergedReasons[info.reason]);
  CHECK(tested >= 2, "(b) only %d steps in the quadratic regime above the noise floor\n", (int)tested);
  CHECK(info.xnorm > 10, "(b) not the buckled orbit: |x| = %g\n", (double)info.xnorm);
  CHECK(info.residual <= 1e-8 * info.xnorm, "(b) final |N|/|x| = %g > 1e-8\n", (double)(info.residual / info.xnorm));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "    %d steps tested; final |N|/|x| = %.3e (tolerance 1e-8)\n", (int)tested,
                        (double)(info.residual / info.xnorm)));
  PetscCall(CaseDestroy(&c));
  PetscFunctionReturn(0);
}

/* (c) A genuine period-2 orbit: N = 32, sigma = 0.75, mu = 1.2e6, guess evolve:20. Re-integrated outside the
   solver (two separate one-period integrations, so a different step sequence from the solver's): kappa after
   2 T equals kappa at 0 to 1e-6 relative; kappa after T differs by more than 0.5 |x| (not period 1). */
static PetscErrorCode TestPeriod2(void)
{
  Case             c;
  OrbitInfo        info;
  PetscReal       *x, *R0, *R1, *R2, *k1, *k2, r2, r1, dR1;
  const PetscReal *Rk;

  PetscFunctionBeginUser;
  PetscCall(CaseCreate("(c) period-2 orbit", "-N 32 -mu 1.2e6 -p 2 -orbit_guess evolve:20", &c));
  PetscCall(OrbitSolve(c.o));
  PetscCall(OrbitGetInfo(c.o, &info));
  PetscCall(PrintInfo(&info));
  PetscCall(PetscMalloc4(c.m, &x, c.n, &R0, c.n, &R1, c.n, &R2));
  PetscCall(PetscMalloc2(c.N - 2, &k1, c.N - 2, &k2));
  PetscCall(GetX(c.o, c.m, x));
  PetscCall(StrobeToPositions(c.s, x, R0));
  PetscCall(IntegratorIntegrate(c.in, 0, c.T, R0, R1));
  PetscCall(IntegratorIntegrate(c.in, c.T, 2 * c.T, R1, R2));
  PetscCall(FilamentCurvature(c.fil, R1, k1));
  PetscCall(FilamentCurvature(c.fil, R2, k2));
  r2 = Dist2(c.m, k2, x) / Norm2(c.m, x);
  r1 = Dist2(c.m, k1, x) / Norm2(c.m, x);
  PetscCall(OrbitGetStates(c.o, &Rk));
  dR1 = DistInf(c.n, R1, &Rk[c.n]);
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "    re-integrated: |kappa(2T) - x|/|x| = %.3e (tolerance 1e-6), |kappa(T) - x|/|x| = %.3f "
                        "(must be > 0.5), |R(T) - reported state 1|_inf = %.2e (tolerance 1e-5)\n",
                        (double)r2, (double)r1, (double)dR1));
  CHECK(info.converged, "(c) Newton did not converge: %s\n", SNESConvergedReasons[info.reason]);
  CHECK(info.minimal_period == 2, "(c) minimal period %d, expected 2\n", (int)info.minimal_period);
  CHECK(info.residual <= 1e-8 * info.xnorm, "(c) solver residual %g relative > 1e-8\n",
        (double)(info.residual / info.xnorm));
  CHECK(r2 <= 1e-6, "(c) re-integrated residual %g > 1e-6\n", (double)r2);
  CHECK(r1 > 0.5, "(c) state after one period is close to the start (%g): not a period-2 orbit\n", (double)r1);
  CHECK(dR1 <= 1e-5, "(c) reported state after one period differs from the re-integrated one by %g\n", (double)dR1);
  PetscCall(PetscFree4(x, R0, R1, R2));
  PetscCall(PetscFree2(k1, k2));
  PetscCall(CaseDestroy(&c));
  PetscFunctionReturn(0);
}

/* Least-squares slope of log y against log x. */
static PetscReal Slope(PetscInt n, const PetscReal *x, const PetscReal *y)
{
  PetscReal sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (PetscInt i = 0; i < n; i++) {
    const PetscReal lx = PetscLog10Real(x[i]), ly = PetscLog10Real(y[i]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

/* Relative frozen central-difference error |(F(x + eps v) - F(x - eps v))/(2 eps) - Jv|/|Jv| with the library's
   scaling eps = e (1 + |x|_inf)/|v|_inf; adaptive = PETSC_TRUE uses StrobeApply (which re-records: call last). */
static PetscErrorCode CDError(Case *c, const PetscReal x[], const PetscReal v[], const PetscReal Jv[], PetscReal e,
                              PetscBool adaptive, PetscReal *err)
{
  PetscReal *d, *yp, *ym, vmax = 0, xmax = 0, eps;

  PetscFunctionBeginUser;
  PetscCall(PetscMalloc3(c->m, &d, c->m, &yp, c->m, &ym));
  for (PetscInt k = 0; k < c->m; k++) {
    vmax = PetscMax(vmax, PetscAbsReal(v[k]));
    xmax = PetscMax(xmax, PetscAbsReal(x[k]));
  }
  eps = e * (1 + xmax) / vmax;
  for (PetscInt k = 0; k < c->m; k++) d[k] = x[k] + eps * v[k];
  if (adaptive) PetscCall(StrobeApply(c->s, d, yp));
  else PetscCall(StrobeApplyFrozen(c->s, d, yp));
  for (PetscInt k = 0; k < c->m; k++) d[k] = x[k] - eps * v[k];
  if (adaptive) PetscCall(StrobeApply(c->s, d, ym));
  else PetscCall(StrobeApplyFrozen(c->s, d, ym));
  for (PetscInt k = 0; k < c->m; k++) d[k] = (yp[k] - ym[k]) / (2 * eps) - Jv[k];
  *err = Norm2(c->m, d) / Norm2(c->m, Jv);
  PetscCall(PetscFree3(d, yp, ym));
  PetscFunctionReturn(0);
}

/* A smooth direction with a reproducible random part. */
static PetscErrorCode Direction(PetscInt m, PetscReal v[])
{
  PetscRandom rnd;

  PetscFunctionBeginUser;
  PetscCall(PetscRandomCreate(PETSC_COMM_SELF, &rnd));
  PetscCall(PetscRandomSetSeed(rnd, 12345));
  PetscCall(PetscRandomSeed(rnd));
  for (PetscInt k = 0; k < m; k++) {
    PetscReal u;
    PetscCall(PetscRandomGetValueReal(rnd, &u));
    v[k] = PetscSinReal(PETSC_PI * (k + 1) / (m + 1)) + 0.5 * (u - 0.5);
  }
  PetscCall(PetscRandomDestroy(&rnd));
  PetscFunctionReturn(0);
}

/* (d) D F^p v at a bent state (mode-2 guess of amplitude 5/L, mu 0.84e6, N = 24) with steps recorded there:
   StrobeDerivativeStep with h0 = 1e-6 against central differences of the FROZEN map for relative e = 1e-1 .. 1e-4
   in half decades (absolute step e (1 + |x|_inf)/|v|_inf, as the library scales it). The difference must fall as
   e^2: fitted slope 2 +- 0.3 over the 3 decades, and by at least 30x per decade. The ADAPTIVE map (StrobeApply)
   is printed only (its noise floor), and so is the spread of D F^p v over h = 1e-4 .. 1e-7 at a nearly straight
   state (evolve:5), where the frozen map carries a roundoff floor of ~1e-9 (1/L) that D F^p v divides by h. */
static PetscErrorCode TestDerivative(void)
{
  Case           c;
  PetscReal     *x, *v, *Jv, *J2, es[7], err[7], slope;
  const PetscInt ne = 7;

  PetscFunctionBeginUser;
  PetscCall(
      CaseCreate("(d) frozen-step derivative", "-N 24 -mu 0.84e6 -orbit_guess mode:2 -orbit_guess_amplitude 5", &c));
  PetscCall(PetscMalloc4(c.m, &x, c.m, &v, c.m, &Jv, c.m, &J2));
  PetscCall(GetX(c.o, c.m, x)); /* the guess */
  PetscCall(Direction(c.m, v));
  PetscCall(StrobeRecordAt(c.s, x));
  PetscCall(StrobeDerivativeStep(c.s, v, 1e-6, Jv));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "    |x| = %.3e, |v| = %.3e, |Jv| = %.3e (h0 = 1e-6)\n", (double)Norm2(c.m, x),
                        (double)Norm2(c.m, v), (double)Norm2(c.m, Jv)));
  for (PetscInt i = 0; i < ne; i++) {
    es[i] = PetscPowReal(10, -1 - 0.5 * i);
    PetscCall(CDError(&c, x, v, Jv, es[i], PETSC_FALSE, &err[i]));
    PetscCall(
        PetscPrintf(PETSC_COMM_SELF, "    frozen   e = %.1e: |CD - Jv|/|Jv| = %.3e\n", (double)es[i], (double)err[i]));
  }
  slope = Slope(ne, es, err);
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "    fitted slope %.3f (tolerance 2 +- 0.3) over e = %.0e .. %.0e\n",
                        (double)slope, (double)es[0], (double)es[ne - 1]));
  CHECK(PetscAbsReal(slope - 2) <= 0.3, "(d) error of the frozen central difference falls with slope %g, not 2\n",
        (double)slope);
  for (PetscInt i = 0; i + 2 < ne; i += 2)
    CHECK(err[i + 2] < err[i] / 30, "(d) error at e = %g (%g) not 30x below e = %g (%g)\n", (double)es[i + 2],
          (double)err[i + 2], (double)es[i], (double)err[i]);
  /* adaptive map: a perturbed start picks other steps, so the difference carries O(tol/e) noise (printed only) */
  for (PetscInt i = 0; i < ne; i++) {
    PetscReal ea;
    PetscCall(CDError(&c, x, v, Jv, es[i], PETSC_TRUE, &ea));
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "    adaptive e = %.1e: |CD - Jv|/|Jv| = %.3e  (not checked)\n",
                          (double)es[i], (double)ea));
  }
  PetscCall(PetscFree4(x, v, Jv, J2));
  PetscCall(CaseDestroy(&c));

  /* nearly straight state: spread of D F^p v with the difference step (printed only) */
  PetscCall(CaseCreate("(d') derivative step at a nearly straight state (printed only)",
                       "-N 24 -mu 0.84e6 -orbit_guess evolve:5", &c));
  PetscCall(PetscMalloc4(c.m, &x, c.m, &v, c.m, &Jv, c.m, &J2));
  PetscCall(GetX(c.o, c.m, x));
  PetscCall(Direction(c.m, v));
  PetscCall(StrobeRecordAt(c.s, x));
  PetscCall(StrobeDerivativeStep(c.s, v, 1e-4, Jv));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "    |x| = %.3e, |Jv| = %.3e (h = 1e-4)\n", (double)Norm2(c.m, x),
                        (double)Norm2(c.m, Jv)));
  for (PetscInt i = 1; i <= 3; i++) {
    const PetscReal h = PetscPowReal(10, -4 - i);
    for (PetscInt k = 0; k < c.m; k++) J2[k] = 0;
    PetscCall(StrobeDerivativeStep(c.s, v, h, J2));
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "    h = %.0e: |J_h v - J_1e-4 v|/|J v| = %.3e  (not checked)\n", (double)h,
                          (double)(Dist2(c.m, J2, Jv) / Norm2(c.m, Jv))));
  }
  PetscCall(PetscFree4(x, v, Jv, J2));
  PetscCall(CaseDestroy(&c));
  PetscFunctionReturn(0);
}

/* (e) Curvature and shape unknowns on the straight orbit at mu = 1e5, N = 16, from the same bent guess (mode 2,
   amplitude 2/L), at rtol 1e-10, atol 1e-12 (see (a)) and -orbit_rtol 1e-7 (in shape space
   the straight orbit is one of a family, any orientation, so D F - I is singular and Newton is only linear at the
   end): both converge and their curvature profiles agree to 1e-6 of the guess amplitude. The buckled orbit is not
   used: it turns by ~5e-3 rad per period (printed by (b)), a fixed point of the curvature map but not of the
   shape map. The bond strains of the two solutions are printed: curvature unknowns rebuild the chain with bond
   length a, while the shape orbit carries the strain of the true periodic orbit. */
static PetscErrorCode TestSpaces(void)
{
  Case        c;
  OrbitInfo   info[2];
  PetscReal  *kap[2], *R, *x, amp = 2, diff, kmax[2], strain[2];
  const char *space[2] = {"curvature", "shape"};

  PetscFunctionBeginUser;
  for (PetscInt s = 0; s < 2; s++) {
    char opts[256];
    PetscCall(PetscSNPrintf(opts, sizeof(opts),
                            "-N 16 -mu 1e5 -orbit_guess mode:2 -orbit_guess_amplitude %g -orbit_space %s -orbit_rtol "
                            "1e-7 -integ_ts_rtol 1e-10 -integ_ts_atol 1e-12",
                            (double)amp, space[s]));
    PetscCall(CaseCreate(s ? "(e) shape space" : "(e) curvature space", opts, &c));
    PetscCall(PetscMalloc1(c.N - 2, &kap[s]));
    PetscCall(PetscMalloc2(c.n, &R, c.m, &x));
    PetscCall(OrbitSolve(c.o));
    PetscCall(OrbitGetInfo(c.o, &info[s]));
    PetscCall(PrintInfo(&info[s]));
    PetscCall(GetX(c.o, c.m, x));
    PetscCall(StrobeToPositions(c.s, x, R));
    PetscCall(FilamentCurvature(c.fil, R, kap[s]));
    PetscCall(FilamentBondStrain(c.fil, R, &strain[s]));
    kmax[s] = 0;
    for (PetscInt i = 0; i < c.N - 2; i++) kmax[s] = PetscMax(kmax[s], PetscAbsReal(kap[s][i]));
    CHECK(info[s].converged, "(e) %s space: Newton did not converge: %s\n", space[s],
          SNESConvergedReasons[info[s].reason]);
    PetscCall(PetscFree2(R, x));
    PetscCall(CaseDestroy(&c));
  }
  diff = DistInf(14, kap[0], kap[1]);
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "    max |kappa|: curvature %.3e, shape %.3e; |kappa_c - kappa_s|_inf = %.3e (tolerance 1e-6 x "
                        "amplitude %g); max bond strain at phase 0: curvature %.2e, shape %.2e (not checked)\n",
                        (double)kmax[0], (double)kmax[1], (double)diff, (double)amp, (double)strain[0],
                        (double)strain[1]));
  CHECK(diff <= 1e-6 * amp, "(e) curvature profiles differ by %g\n", (double)diff);
  PetscCall(PetscFree(kap[0]));
  PetscCall(PetscFree(kap[1]));
  PetscFunctionReturn(0);
}

/* (f) Deflation at mu = 2e5, N = 32, guess evolve:30 (the stroboscopic curvature after 30 periods from the
   perturbed straight filament, |kappa| ~ 10/L). Two distinct buckled period-1 fixed points of the curvature map
   coexist there: Newton from this guess lands on x1 (|x1| = 7.93/L, turning by -1.8e-3 rad per period); with x1
   deflated, Newton from the SAME guess lands on x2 (|x2| = 3.46/L, the opposite buckle, turning by +2.9e-4 rad;
   |x2 - x1|/|x1| = 1.43), measured with this file's COMMON options. The straight orbit (kappa = 0, weakly unstable
   at this mu) is a third solution; the check |x2| > 1 keeps Newton from passing off the straight orbit as the
   second one. (At mu = 0.84e6 no second orbit was reachable from evolve:10: the deflated solve stalls at a
   relative residual ~0.3.) Checks: both solves converge, re-evaluated residuals within the solver's tolerance
   max(1e-8 |x|, atol), |x2 - x1| > 1e-3 max(|x1|, 1), |x2| > 1 (not straight), and the undeflated residual of x1 is
   small while x2 sits far from it. -snes_max_it 15 bounds the cost of a failing solve. One accuracy stage
   (-orbit_adapt_tol 0): which orbit a deflated Newton reaches from a given guess depends on its path, and the
   loose early stages change the path with every change of the integrator (with rodas5p they stall at a local
   minimum of the deflated residual, 5e-2); at the case's tolerance alone it reaches x2 in 6 iterations. */
static PetscErrorCode TestDeflation(void)
{
  Case       c;
  OrbitInfo  i1, i2;
  PetscReal *x1, *x2, d, tol1, tol2, atol;

  PetscFunctionBeginUser;
  PetscCall(CaseCreate("(f) deflation", "-N 32 -mu 2e5 -orbit_guess evolve:30 -snes_max_it 15 -orbit_adapt_tol 0", &c));
  PetscCall(PetscMalloc2(c.m, &x1, c.m, &x2));
  atol = 1e-10 * c.m; /* the library's default -orbit_atol */
  PetscCall(OrbitSolve(c.o));
  PetscCall(OrbitGetInfo(c.o, &i1));
  PetscCall(PrintInfo(&i1));
  PetscCall(GetX(c.o, c.m, x1));
  PetscCall(OrbitAddDeflation(c.o, x1));
  PetscCall(OrbitSetGuessFromString(c.o, "evolve:30"));
  PetscCall(OrbitSolve(c.o));
  PetscCall(OrbitGetInfo(c.o, &i2));
  PetscCall(PrintInfo(&i2));
  PetscCall(GetX(c.o, c.m, x2));
  d    = Dist2(c.m, x1, x2);
  tol1 = PetscMax(1e-8 * i1.xnorm, atol);
  tol2 = PetscMax(1e-8 * i2.xnorm, atol);
  PetscCall(PetscPrintf(
      PETSC_COMM_SELF, "    x1: |x1| = %.4e, residual %.3e (tolerance %.2e), minimal period %d, rotation %.3e rad\n",
      (double)i1.xnorm, (double)i1.residual, (double)tol1, (int)i1.minimal_period, (double)i1.rotation));
  PetscCall(PetscPrintf(
      PETSC_COMM_SELF, "    x2: |x2| = %.4e, residual %.3e (tolerance %.2e), minimal period %d, rotation %.3e rad\n",
      (double)i2.xnorm, (double)i2.residual, (double)tol2, (int)i2.minimal_period, (double)i2.rotation));
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "    |x2 - x1| = %.4e, relative to max(|x1|, 1): %.3e (must be > 1e-3); |x2| must be > 1 (not "
                        "the straight orbit)\n",
                        (double)d, (double)(d / PetscMax(i1.xnorm, 1))));
  CHECK(i1.converged, "(f) the first solve did not converge: %s\n", SNESConvergedReasons[i1.reason]);
  CHECK(i2.converged, "(f) the deflated solve did not converge: %s\n", SNESConvergedReasons[i2.reason]);
  CHECK(i1.residual <= tol1, "(f) first orbit residual %g > %g\n", (double)i1.residual, (double)tol1);
  CHECK(i2.residual <= tol2, "(f) second orbit residual %g > %g\n", (double)i2.residual, (double)tol2);
  CHECK(d > 1e-3 * PetscMax(i1.xnorm, 1), "(f) the deflated solve returned the same orbit (|x2 - x1| = %g)\n",
        (double)d);
  CHECK(i2.xnorm > 1, "(f) the deflated solve returned the straight orbit (|x2| = %g), not a second buckled one\n",
        (double)i2.xnorm);
  PetscCall(PetscFree2(x1, x2));
  PetscCall(CaseDestroy(&c));
  PetscFunctionReturn(0);
}

/* (g) A GMRES breakdown ends the solve with its reason and the best iterate. No map of this problem gives an exactly
   singular D F^p - I, so the breakdown is injected: the Newton operator is replaced by zero, GMRES's first Arnoldi
   vector maps to 0 and its Hessenberg diagonal is exactly zero (PETSc: KSP_DIVERGED_BREAKDOWN). Checked: SNES stops
   with DIVERGED_LINEAR_SOLVE after 0 Newton iterations, the KSP reason is the breakdown, the report's diagnosis says
   so, and the solution kept is the guess (the only and best iterate) with its residual. */
static PetscErrorCode ZeroMult(Mat A, Vec V, Vec Y)
{
  PetscFunctionBeginUser;
  PetscCall(VecZeroEntries(Y));
  PetscFunctionReturn(0);
}

static PetscErrorCode KeepJacobian(SNES snes, Vec X, Mat A, Mat P, void *ctx)
{
  PetscFunctionBeginUser;
  PetscFunctionReturn(0);
}

static PetscErrorCode TestBreakdown(void)
{
  Case               c;
  OrbitInfo          info;
  SNES               snes;
  KSP                ksp;
  KSPConvergedReason kr;
  Mat                Z;
  PetscViewer        sv;
  char               report[8192] = "";
  const char        *text         = "GMRES broke down, the Krylov space stopped growing";
  PetscReal         *x0, *x, d;

  PetscFunctionBeginUser;
  PetscCall(CaseCreate("(g) GMRES breakdown",
                       "-N 16 -mu 1e5 -orbit_guess mode:2 -orbit_guess_amplitude 2 -orbit_adapt_tol 0", &c));
  PetscCall(PetscMalloc2(c.m, &x0, c.m, &x));
  PetscCall(OrbitSetGuessFromString(c.o, "mode:2"));
  PetscCall(GetX(c.o, c.m, x0));
  PetscCall(OrbitGetSNES(c.o, &snes));
  PetscCall(MatCreateShell(PETSC_COMM_SELF, c.m, c.m, c.m, c.m, NULL, &Z));
  PetscCall(MatShellSetOperation(Z, MATOP_MULT, (void (*)(void))ZeroMult));
  PetscCall(SNESSetJacobian(snes, Z, Z, KeepJacobian, NULL));
  PetscCall(OrbitSolve(c.o));
  PetscCall(OrbitGetInfo(c.o, &info));
  PetscCall(PrintInfo(&info));
  PetscCall(SNESGetKSP(snes, &ksp));
  PetscCall(KSPGetConvergedReason(ksp, &kr));
  PetscCall(
      PetscViewerASCIIOpen(PETSC_COMM_SELF, "test_orbit_breakdown.txt", &sv)); /* OrbitView needs an ASCII viewer */
  PetscCall(OrbitView(c.o, sv));
  PetscCall(PetscViewerDestroy(&sv));
  {
    FILE  *fp = fopen("test_orbit_breakdown.txt", "r");
    size_t nr;
    PetscCheck(fp, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "cannot read back test_orbit_breakdown.txt");
    nr         = fread(report, 1, sizeof(report) - 1, fp);
    report[nr] = 0;
    fclose(fp);
  }
  PetscCall(GetX(c.o, c.m, x));
  d = DistInf(c.m, x, x0);
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "    KSP %s; |x - guess|_inf = %g; report:\n%s", KSPConvergedReasons[kr],
                        (double)d, report));
  CHECK(!info.converged && info.reason == SNES_DIVERGED_LINEAR_SOLVE,
        "(g) SNES reason %s, expected DIVERGED_LINEAR_SOLVE\n", SNESConvergedReasons[info.reason]);
  CHECK(kr == KSP_DIVERGED_BREAKDOWN, "(g) KSP reason %s, expected DIVERGED_BREAKDOWN\n", KSPConvergedReasons[kr]);
  CHECK(info.newton == 0, "(g) %d Newton iterations, expected 0 (the first linear solve breaks down)\n",
        (int)info.newton);
  CHECK(strstr(report, "diagnosis: GMRES did not solve the Newton system (KSP DIVERGED_BREAKDOWN") &&
            strstr(report, text),
        "(g) the report does not say that GMRES broke down\n");
  CHECK(d == 0, "(g) the solution kept is not the guess (|x - guess| = %g)\n", (double)d);
  CHECK(PetscIsNormalReal(info.residual) && info.residual > 0.1,
        "(g) residual of the kept iterate %g: not the guess's (finite, O(1))\n", (double)info.residual);
  PetscCall(MatDestroy(&Z));
  PetscCall(PetscFree2(x0, x));
  PetscCall(CaseDestroy(&c));
  PetscFunctionReturn(0);
}

/* (h) The composed map of a period-2 branch from a doubling (StrobeSetLegs(s, 2), src/cont_switch.c), in curvature
   unknowns at a strongly bent state (N = 16, mu 0.84e6, mode-2 guess of amplitude 5/L), against the one-period map G
   on the same integrator:
   - F(x) = G(G(x)) to 1e-7 relative (the second leg starts at t = T instead of 0: the same steps up to rounding of
     the forcing phase, so the two agree to the step controller's sensitivity, far below the integrator tolerance);
   - its frozen replay at the record equals the adaptive map to 1e-12 relative;
   - D F v (frozen central difference, h = 1e-5) equals the chain D G(G(x)) D G(x) v to 1e-5 relative;
   - in shape unknowns the composed map equals the two-period integration to 1e-6 relative (rtol 1e-9).
   The two-period integration in curvature unknowns, which restarts only once, is printed against F (not checked):
   it differs where the bonds are strained at t = T, which is why a doubling's branch uses F. */
static PetscErrorCode TestLegs(void)
{
  const char *opts[2] = {"-N 16 -mu 0.84e6 -p 2 -orbit_guess mode:2 -orbit_guess_amplitude 5",
                         "-N 16 -mu 0.84e6 -p 2 -orbit_space shape -orbit_guess mode:2 -orbit_guess_amplitude 5"};

  PetscFunctionBeginUser;
  for (PetscInt sp = 0; sp < 2; sp++) {
    Case       c;
    Strobe     g;
    PetscReal *x, *y, *yf, *y1, *y2, *yc, *v, *d, *w, *dw, e;
    PetscCall(
        CaseCreate(sp ? "(h') composed map, shape unknowns" : "(h) composed map, curvature unknowns", opts[sp], &c));
    PetscCall(PetscMalloc1(10 * c.m, &x));
    y = x + c.m, yf = y + c.m, y1 = yf + c.m, y2 = y1 + c.m, yc = y2 + c.m, v = yc + c.m, d = v + c.m, w = d + c.m,
    dw = w + c.m;
    PetscCall(GetX(c.o, c.m, x));
    PetscCall(StrobeApply(c.s, x, yc)); /* the two-period integration, one restart */
    PetscCall(StrobeSetLegs(c.s, 2));
    PetscCall(StrobeApply(c.s, x, y));
    e = Dist2(c.m, y, yc) / Norm2(c.m, y);
    PetscCall(
        PetscPrintf(PETSC_COMM_SELF,
                    "    |F(x) - Phi_2T(x)| / |F(x)| = %.3e (the 2-period integration without the restart at T)%s\n",
                    (double)e, sp ? "" : ", not checked"));
    if (sp)
      CHECK(e <= 1e-6,
            "(h') in shape unknowns the composed map differs from the 2-period integration by %g relative (tolerance "
            "1e-6)\n",
            (double)e);
    else {
      PetscCall(StrobeApplyFrozen(c.s, x, yf));
      e = Dist2(c.m, y, yf) / Norm2(c.m, y);
      PetscCall(PetscPrintf(PETSC_COMM_SELF, "    frozen replay vs adaptive: %.3e relative\n", (double)e));
      CHECK(e <= 1e-12, "(h) the frozen replay of the composed map differs from it by %g relative (tolerance 1e-12)\n",
            (double)e);
      PetscCall(Direction(c.m, v));
      PetscCall(StrobeDerivativeStep(c.s, v, 1e-5, d));
      PetscCall(StrobeCreate(c.in, &g)); /* the one-period map on the same integrator */
      PetscCall(StrobeSetOptionsPrefix(g, "orbit_")); /* the programs' -orbit_* map options */
      PetscCall(StrobeSetFromOptions(g));
      PetscCall(StrobeApply(g, x, y1));
      PetscCall(StrobeDerivativeStep(g, v, 1e-5, w));
      PetscCall(StrobeApply(g, y1, y2));
      PetscCall(StrobeDerivativeStep(g, w, 1e-5, dw));
      e = Dist2(c.m, y, y2) / Norm2(c.m, y);
      PetscCall(PetscPrintf(PETSC_COMM_SELF, "    |F(x) - G(G(x))| / |F(x)| = %.3e\n", (double)e));
      CHECK(e <= 1e-7, "(h) the composed map differs from G(G(x)) by %g relative (tolerance 1e-7)\n", (double)e);
      e = Dist2(c.m, d, dw) / Norm2(c.m, dw);
      PetscCall(PetscPrintf(PETSC_COMM_SELF, "    |D F v - D G D G v| / |D G D G v| = %.3e (|D F v| = %.3e)\n",
                            (double)e, (double)Norm2(c.m, d)));
      CHECK(e <= 1e-5,
            "(h) the composed map's derivative differs from the chain rule by %g relative (tolerance 1e-5)\n",
            (double)e);
      PetscCall(StrobeDestroy(&g));
    }
    PetscCall(PetscFree(x));
    PetscCall(CaseDestroy(&c));
  }
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  PetscLogDouble t0, t1;
  char           only[64] = "abcdefgh";

  PetscFunctionBeginUser;
  PetscCall(PetscInitialize(&argc, &argv, NULL, NULL));
  PetscCall(PetscOptionsGetString(NULL, NULL, "-only", only, sizeof(only), NULL)); /* e.g. -only bd */
  PetscCall(PetscTime(&t0));
  if (strchr(only, 'a')) PetscCall(TestStraight());
  if (strchr(only, 'b')) PetscCall(TestQuadratic("fd"));
  if (strchr(only, 'b')) PetscCall(TestQuadratic("tangent")); /* the map's tangent, central differences inside */
  if (strchr(only, 'c')) PetscCall(TestPeriod2());
  if (strchr(only, 'd')) PetscCall(TestDerivative());
  if (strchr(only, 'e')) PetscCall(TestSpaces());
  if (strchr(only, 'f')) PetscCall(TestDeflation());
  if (strchr(only, 'g')) PetscCall(TestBreakdown());
  if (strchr(only, 'h')) PetscCall(TestLegs());
  PetscCall(PetscTime(&t1));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "%s: %d failures (%.1f s)\n", failures ? "FAILED" : "OK", (int)failures,
                        (double)(t1 - t0)));
  PetscCall(PetscFinalize());
  return failures ? 1 : 0;
}

/* Unit tests of the integrator against exact facts: a straight chain in steady and periodic shear turns by
   cot(phi) = cot(phi0) + int gamma_dot (and returns after one period), the observed convergence order of each
   fixed-step method (rodas5p also in the co-rotating frame), the relaxation rate of a bent filament against the slowest
   bending eigenvalue of the Jacobian, Cash-Karp against the implicit default, bitwise determinism and the frozen-step
   replay, and which method the defaults select; the co-rotating frame's Jacobian, straight chains and accuracy. */
#include <private/filamentimpl.h>
#include <integrator.h>
#include <private/integratorimpl.h>
#include <petscblaslapack.h>

#include "check.h"

/* A planar filament; the initial state (angle in degrees, perturbation amplitude and mode) set directly. */
static PetscErrorCode MakeFilament(PetscInt N, PetscReal mu, FilamentFlow flow, PetscReal angle, PetscReal perturb,
                                   PetscInt mode, Filament *f)
{
  PetscFunctionBeginUser;
  PetscCall(FilamentCreate(PETSC_COMM_SELF, f));
  PetscCall(FilamentSetBeads(*f, N, 2));
  PetscCall(FilamentSetParameters(*f, mu, 0.75, 16, 1));
  PetscCall(FilamentSetFlow(*f, flow));
  (*f)->init_angle        = angle * PETSC_PI / 180;
  (*f)->init_perturb      = perturb;
  (*f)->init_perturb_mode = mode;
  PetscCall(FilamentSetUp(*f));
  PetscFunctionReturn(0);
}

/* An integrator configured by "key value" pairs (NULL-terminated, keys without the leading "-integ_"): each is
   set in the options database, must be used by IntegratorSetFromOptions, and is removed again afterwards so
   that the next configuration starts clean. */
static PetscErrorCode MakeIntegrator(Filament f, const char *const opts[], Integrator *in)
{
  char key[128];

  PetscFunctionBeginUser;
  for (PetscInt k = 0; opts && opts[k]; k += 2) {
    PetscCall(PetscSNPrintf(key, sizeof(key), "-integ_%s", opts[k]));
    PetscCall(PetscOptionsSetValue(NULL, key, opts[k + 1]));
  }
  PetscCall(IntegratorCreate(f, in));
  PetscCall(IntegratorSetFromOptions(*in));
  for (PetscInt k = 0; opts && opts[k]; k += 2) {
    PetscBool used;
    PetscCall(PetscSNPrintf(key, sizeof(key), "-integ_%s", opts[k]));
    PetscCall(PetscOptionsUsed(NULL, key + 1, &used)); /* the database stores names without the dash */
    CHECK(used, "option %s %s was not used by IntegratorSetFromOptions\n", key, opts[k + 1]);
    PetscCall(PetscOptionsClearValue(NULL, key));
  }
  PetscFunctionReturn(0);
}

static PetscReal MaxDiff(PetscInt n, const PetscReal *x, const PetscReal *y)
{
  PetscReal m = 0;
  for (PetscInt i = 0; i < n; i++) m = PetscMax(m, PetscAbsReal(x[i] - y[i]));
  return m;
}

/* Angle of the end-to-end vector in (0, pi) from cot(phi). */
static PetscReal AngleFromCot(PetscReal c)
{
  return PetscAtan2Real(1.0, c);
}

/* (a, b) A straight chain stays straight in any linear flow; in shear u = gamma_dot(t) y its end-to-end angle obeys
   phi' = -gamma_dot sin^2 phi, i.e. cot(phi(t)) = cot(phi0) + int_0^t gamma_dot, for any stiffness. */
static PetscErrorCode TestRigidShear(FilamentFlow flow)
{
  const PetscReal phi0 = 60, tol = flow == FILAMENT_FLOW_STEADY ? 1e-7 : 1e-8;
  Filament        f;
  Integrator      in;
  PetscInt        n;
  PetscReal      *R0, *R1, *kap, T, cot0, kmax = 0, times[4];
  const PetscInt  ntimes = flow == FILAMENT_FLOW_STEADY ? 4 : 3;

  PetscFunctionBeginUser;
  PetscCall(MakeFilament(16, 50, flow, phi0, 0, 1, &f));
  PetscCall(MakeIntegrator(f, NULL, &in));
  PetscCall(FilamentGetStateSize(f, &n));
  PetscCall(FilamentGetPeriod(f, &T));
  PetscCall(PetscMalloc3(n, &R0, n, &R1, f->N, &kap));
  PetscCall(FilamentInitialState(f, R0));
  cot0 = 1 / PetscTanReal(phi0 * PETSC_PI / 180);
  if (flow == FILAMENT_FLOW_STEADY) {
    times[0] = 0.5;
    times[1] = 1;
    times[2] = 2.5;
    times[3] = 6;
  } else {
    times[0] = T / 4;
    times[1] = T / 2;
    times[2] = T;
  }
  for (PetscInt k = 0; k < ntimes; k++) {
    const PetscReal t = times[k];
    PetscReal       phi, ex, G, err;
    if (flow == FILAMENT_FLOW_STEADY) G = t;
    else G = (1 - PetscCosReal(f->sigma * t)) / f->sigma; /* int_0^t sin(sigma s) ds */
    PetscCall(IntegratorIntegrate(in, 0, t, R0, R1));
    PetscCall(FilamentOrientation(f, R1, &phi));
    PetscCall(FilamentCurvature(f, R1, kap));
    for (PetscInt i = 0; i < f->N - 2; i++) kmax = PetscMax(kmax, PetscAbsReal(kap[i]));
    ex  = AngleFromCot(cot0 + G);
    err = PetscAbsReal(phi - ex);
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "rigid %s shear: t = %-8.4f phi = %.12f exact %.12f |error| %.2e (tol %.0e)\n",
                          FilamentFlows[flow], (double)t, (double)phi, (double)ex, (double)err, (double)tol));
    CHECK(err <= tol, "rigid %s shear at t = %g: angle error %g > %g\n", FilamentFlows[flow], (double)t, (double)err,
          (double)tol);
  }
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "rigid %s shear: the chain stays straight: max |kappa| %.2e (tol 1e-8)\n",
                        FilamentFlows[flow], (double)kmax));
  CHECK(kmax <= 1e-8, "rigid %s shear: the straight chain bent, max |kappa| %g\n", FilamentFlows[flow], (double)kmax);
  if (flow == FILAMENT_FLOW_PERIODIC) { /* the forcing integrates to zero over a period: the orientation returns */
    PetscReal phi, dphi;
    PetscCall(FilamentOrientation(f, R1, &phi));
    dphi = PetscAbsReal(phi - phi0 * PETSC_PI / 180);
    PetscCall(PetscPrintf(
        PETSC_COMM_SELF,
        "rigid periodic shear: orientation after one period T = %.6f differs from the start by %.2e rad (tol %.0e)\n",
        (double)T, (double)dphi, (double)tol));
    CHECK(dphi <= tol, "periodic shear: orientation does not return after one period: %g > %g\n", (double)dphi,
          (double)tol);
  }
  PetscCall(PetscFree3(R0, R1, kap));
  PetscCall(IntegratorDestroy(&in));
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

/* Eigenvalues of dV/dR at (t, R) by LAPACK geev, real parts sorted ascending (most negative first); also the
   largest |imaginary part| and the spectral radius. */
static PetscErrorCode JacobianSpectrum(Filament f, PetscReal t, const PetscReal R[], PetscReal wr[], PetscReal *maxim,
                                       PetscReal *radius)
{
  PetscInt     n;
  PetscBLASInt bn, lwork, info;
  PetscReal   *J, *wi, *work;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetStateSize(f, &n));
  PetscCall(PetscBLASIntCast(n, &bn));
  lwork = 8 * bn;
  PetscCall(PetscMalloc3(n * n, &J, n, &wi, 8 * n, &work));
  PetscCall(FilamentVelocityJacobian(f, t, R, n, J));
  LAPACKgeev_("N", "N", &bn, J, &bn, wr, wi, NULL, &bn, NULL, &bn, work, &lwork, &info);
  PetscCheck(!info, PETSC_COMM_SELF, PETSC_ERR_LIB, "LAPACK geev failed: info %d", (int)info);
  *maxim  = 0;
  *radius = 0;
  for (PetscInt i = 0; i < n; i++) {
    *maxim  = PetscMax(*maxim, PetscAbsReal(wi[i]));
    *radius = PetscMax(*radius, PetscSqrtReal(wr[i] * wr[i] + wi[i] * wi[i]));
  }
  PetscCall(PetscSortReal(n, wr));
  PetscCall(PetscFree3(J, wi, work));
  PetscFunctionReturn(0);
}

/* (c) Observed order of fixed-step methods (TSADAPTNONE, dt = t1/n exactly representable): max-norm error at t1
   against a tight adaptive reference, for n, 2n, 4n steps; the least-squares slope of log error against log dt
   must be within 0.4 of the nominal order. Two cases, N = 8, periodic shear, bent start (-init_perturb 0.05):
   non-stiff (mu = 1e5, spectral radius ~1, h rho <= 0.13): every method; mildly stiff (mu = 3e3, radius ~33,
   h rho up to 4): the implicit methods must keep their order (no order reduction), while for the explicit ones
   the error there is that of the damped stiff modes, ~ (h rho)^(p+1), so only "not below p - 0.4" is checked. */
typedef struct {
  const char *label;
  const char *type, *subkey, *subtype;
  PetscReal   order;
  PetscInt    n[2]; /* coarsest number of steps: non-stiff, stiff case */
  PetscBool   expl;
} OrderCase;

static PetscErrorCode TestOrders(PetscReal mu, PetscReal t1, PetscBool stiff)
{
  const PetscInt  N       = 8;
  const PetscReal slack   = 0.4;
  const OrderCase cases[] = {
    {"TSRK ck5",       TSRK,      "ts_rk_type",      "ck5",     5, {8, 8},   PETSC_TRUE },
    {"TSRK 4",         TSRK,      "ts_rk_type",      "4",       4, {8, 8},   PETSC_TRUE },
    {"TSROSW rodasp",  TSROSW,    "ts_rosw_type",    "rodasp",  4, {16, 8},  PETSC_FALSE},
    {"TS rodas5p",     "rodas5p", NULL,              NULL,      5, {8, 8},   PETSC_FALSE},
    {"rodas5p corot.", "rodas5p", "frame",           "corotating", 5, {8, 8}, PETSC_FALSE},
    {"TSROSW ra34pw2", TSROSW,    "ts_rosw_type",    "ra34pw2", 3, {16, 16}, PETSC_FALSE},
    {"TSARKIMEX 3",    TSARKIMEX, "ts_arkimex_type", "3",       3, {16, 16}, PETSC_FALSE},
    {"TSBDF 2",        TSBDF,     "ts_bdf_order",    "2",       2, {64, 64}, PETSC_FALSE},
  };
  const char *const ref[] = {"ts_rtol", "1e-13", "ts_atol", "1e-15", NULL};
  const char *const ck[]  = {"ts_type", "rk", "ts_rk_type", "ck5", "ts_rtol", "1e-13", "ts_atol", "1e-15", NULL};
  Filament          f;
  Integrator        in;
  PetscInt          n;
  PetscReal        *R0, *Rref, *R1, *Rck, *wr, maxim, radius, refdiff;

  PetscFunctionBeginUser;
  PetscCall(MakeFilament(N, mu, FILAMENT_FLOW_PERIODIC, 90, 0.05, 1, &f));
  PetscCall(FilamentGetStateSize(f, &n));
  PetscCall(PetscMalloc5(n, &R0, n, &Rref, n, &R1, n, &Rck, n, &wr));
  PetscCall(FilamentInitialState(f, R0));
  PetscCall(JacobianSpectrum(f, 0, R0, wr, &maxim, &radius));
  /* reference: RODASP adaptive at rtol 1e-13, confirmed by Cash-Karp at the same tolerance */
  PetscCall(MakeIntegrator(f, ref, &in));
  PetscCall(IntegratorIntegrate(in, 0, t1, R0, Rref));
  PetscCall(IntegratorDestroy(&in));
  PetscCall(MakeIntegrator(f, ck, &in));
  PetscCall(IntegratorIntegrate(in, 0, t1, R0, Rck));
  PetscCall(IntegratorDestroy(&in));
  refdiff = MaxDiff(n, Rref, Rck);
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "order, %s case (N = %d, mu = %g, t1 = %g, Jacobian spectral radius %.3g): reference rodasp vs "
                        "ck5 at rtol 1e-13 differ by %.2e (tol 1e-12); state moved by %.2e\n",
                        stiff ? "mildly stiff" : "non-stiff", (int)N, (double)mu, (double)t1, (double)radius,
                        (double)refdiff, (double)MaxDiff(n, R0, Rref)));
  CHECK(refdiff <= 1e-12, "order reference: rodasp and ck5 at rtol 1e-13 differ by %g\n", (double)refdiff);
  for (size_t c = 0; c < sizeof(cases) / sizeof(cases[0]); c++) {
    PetscReal err[3], lx[3], ly[3], sx = 0, sy = 0, sxx = 0, sxy = 0, slope;
    PetscBool ok;
    for (PetscInt k = 0; k < 3; k++) {
      const PetscInt    steps = cases[c].n[stiff] << k;
      char              dt[64];
      const char *const opts[] = {
          "ts_type", cases[c].type,   "ts_adapt_type",  "none", "dt0",
          dt,        cases[c].subkey, cases[c].subtype, NULL}; /* subkey NULL (no subtypes) ends the list there */
      IntegratorStats   st;
      PetscCall(PetscSNPrintf(dt, sizeof(dt), "%.17g", (double)(t1 / steps)));
      PetscCall(MakeIntegrator(f, opts, &in));
      PetscCall(IntegratorIntegrate(in, 0, t1, R0, R1));
      PetscCall(IntegratorGetStats(in, &st));
      CHECK(st.steps == steps, "%s: %d steps taken, expected %d\n", cases[c].label, (int)st.steps, (int)steps);
      PetscCall(IntegratorDestroy(&in));
      err[k] = MaxDiff(n, R1, Rref);
      lx[k]  = PetscLog10Real(t1 / steps);
      ly[k]  = PetscLog10Real(err[k]);
      sx += lx[k];
      sy += ly[k];
      sxx += lx[k] * lx[k];
      sxy += lx[k] * ly[k];
    }
    slope = (3 * sxy - sx * sy) / (3 * sxx - sx * sx);
    ok    = stiff && cases[c].expl ? (PetscBool)(slope >= cases[c].order - slack)
                                   : (PetscBool)(PetscAbsReal(slope - cases[c].order) <= slack);
    PetscCall(PetscPrintf(
        PETSC_COMM_SELF,
        "order %-8s %-15s n = %3d,%3d,%3d (h rho %.2f..%.2f): errors %.2e %.2e %.2e, pairwise %.2f %.2f, fitted %.2f "
        "(%s %g%s%g)\n",
        stiff ? "stiff" : "nonstiff", cases[c].label, (int)cases[c].n[stiff], (int)(2 * cases[c].n[stiff]),
        (int)(4 * cases[c].n[stiff]), (double)(radius * t1 / (4 * cases[c].n[stiff])),
        (double)(radius * t1 / cases[c].n[stiff]), (double)err[0], (double)err[1], (double)err[2],
        (double)PetscLog2Real(err[0] / err[1]), (double)PetscLog2Real(err[1] / err[2]), (double)slope,
        ok ? "ok:" : "FAIL:", (double)cases[c].order, stiff && cases[c].expl ? " - " : " +- ", (double)slack));
    CHECK(ok, "%s: observed order %g, nominal %g\n", cases[c].label, (double)slope, (double)cases[c].order);
    CHECK(err[2] >= 100 * refdiff && err[2] >= 1e-12, "%s: finest error %g too close to the reference error %g\n",
          cases[c].label, (double)err[2], (double)refdiff);
  }
  PetscCall(PetscFree5(R0, Rref, R1, Rck, wr));
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

/* (d) Relaxation without flow: the bending energy of a weakly bent filament decays as exp(2 lambda_1 t), lambda_1 the
   slowest nonzero eigenvalue of dV/dR at the straight state (the 3 planar rigid motions have eigenvalue 0). */
static PetscErrorCode SlowestBendingRate(Filament f, PetscReal *lambda1, PetscReal *lambda2)
{
  PetscInt   n;
  PetscReal *R, *wr, maxim, radius, zmax = 0, A = f->init_perturb;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetStateSize(f, &n));
  PetscCall(PetscMalloc2(n, &R, n, &wr));
  f->init_perturb = 0;
  PetscCall(FilamentInitialState(f, R));
  f->init_perturb = A;
  PetscCall(JacobianSpectrum(f, 0, R, wr, &maxim, &radius));
  CHECK(maxim <= 1e-8 * radius, "relaxation: Jacobian at the straight state has complex eigenvalues (max |Im| %g)\n",
        (double)maxim);
  /* the three closest to 0 (the largest, from either side) are the rigid motions; then the slowest decay */
  for (PetscInt i = n - 3; i < n; i++) zmax = PetscMax(zmax, PetscAbsReal(wr[i]));
  *lambda1 = wr[n - 4];
  *lambda2 = wr[n - 5];
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "relaxation: spectrum at the straight state: rigid-motion eigenvalues |lambda| <= %.1e (tol "
                        "%.0e = 1e-9 x radius %.2e), max |Im| %.1e, slowest bending %.6e, next %.6e\n",
                        (double)zmax, (double)(1e-9 * radius), (double)radius, (double)maxim, (double)*lambda1,
                        (double)*lambda2));
  CHECK(zmax <= 1e-9 * radius, "relaxation: rigid-motion eigenvalues not zero: %g\n", (double)zmax);
  CHECK(*lambda1 < -1e3 * zmax, "relaxation: slowest bending eigenvalue %g not separated from zero\n",
        (double)*lambda1);
  PetscCall(PetscFree2(R, wr));
  PetscFunctionReturn(0);
}

static PetscErrorCode TestRelaxation(PetscInt N, PetscBool integrate)
{
  const PetscReal mu = 5e3, tol = 0.01;
  Filament        f;
  Integrator      in;
  PetscInt        n;
  PetscReal      *R0, *R1, *R2, l1, l2, t1, t2, eb1, eb2, es, rate;

  PetscFunctionBeginUser;
  PetscCall(MakeFilament(N, mu, FILAMENT_FLOW_NONE, 90, 1e-3, 1, &f));
  PetscCall(FilamentGetStateSize(f, &n));
  PetscCall(SlowestBendingRate(f, &l1, &l2));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "relaxation N = %d: C_1 = -lambda_1 mu = %.1f, C_2 (next mode) = %.1f%s\n",
                        (int)N, (double)(-l1 * mu), (double)(-l2 * mu),
                        N == 256 ? " (reference: 4714, 34101 for N = 256)" : ""));
  if (N == 256)
    CHECK(PetscAbsReal(-l1 * mu / 4714 - 1) < 0.02, "relaxation N = 256: C_1 = %g, the reference is 4714\n",
          (double)(-l1 * mu));
  if (integrate) {
    PetscCall(PetscMalloc3(n, &R0, n, &R1, n, &R2));
    PetscCall(FilamentInitialState(f, R0));
    PetscCall(MakeIntegrator(f, NULL, &in));
    t1 = 2 / -l1; /* the next symmetric mode decays ~25x faster than mode 1: gone by t1 */
    t2 = 5 / -l1;
    PetscCall(IntegratorIntegrate(in, 0, t1, R0, R1));
    PetscCall(IntegratorIntegrate(in, t1, t2, R1, R2));
    PetscCall(FilamentEnergy(f, R1, &eb1, &es));
    PetscCall(FilamentEnergy(f, R2, &eb2, &es));
    rate = PetscLogReal(eb2 / eb1) / (2 * (t2 - t1));
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "relaxation N = %d, mu = %g: bending energy %.4e -> %.4e over [%.4f, %.4f]: decay rate %.8e, "
                          "eigenvalue %.8e, relative difference %.2e (tol %g)\n",
                          (int)N, (double)mu, (double)eb1, (double)eb2, (double)t1, (double)t2, (double)rate,
                          (double)l1, (double)PetscAbsReal(rate / l1 - 1), (double)tol));
    CHECK(PetscAbsReal(rate / l1 - 1) <= tol, "relaxation: measured decay rate %g, eigenvalue %g\n", (double)rate,
          (double)l1);
    PetscCall(PetscFree3(R0, R1, R2));
    PetscCall(IntegratorDestroy(&in));
  }
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

/* (e) Cash-Karp (explicit, adaptive) and the default implicit method agree over one period to their tolerances. */
static PetscErrorCode TestCashKarpVsDefault(void)
{
  const PetscReal   tol  = 1e-8; /* 100 x rtol: the map amplifies local errors */
  const char *const ck[] = {"ts_type", "rk", "ts_rk_type", "ck5", NULL};
  Filament          f;
  Integrator        a, b;
  PetscInt          n;
  PetscReal        *R0, *Ra, *Rb, T, rtol, atol, d;
  IntegratorStats   sa, sb;

  PetscFunctionBeginUser;
  PetscCall(MakeFilament(12, 1e4, FILAMENT_FLOW_PERIODIC, 90, 1e-2, 2, &f));
  PetscCall(FilamentGetStateSize(f, &n));
  PetscCall(FilamentGetPeriod(f, &T));
  PetscCall(PetscMalloc3(n, &R0, n, &Ra, n, &Rb));
  PetscCall(FilamentInitialState(f, R0));
  PetscCall(MakeIntegrator(f, NULL, &a));
  PetscCall(MakeIntegrator(f, ck, &b));
  PetscCall(IntegratorIntegrate(a, 0, T, R0, Ra));
  PetscCall(IntegratorIntegrate(b, 0, T, R0, Rb));
  PetscCall(IntegratorGetStats(a, &sa));
  PetscCall(IntegratorGetStats(b, &sb));
  PetscCall(IntegratorGetTolerances(a, &rtol, &atol));
  d = MaxDiff(n, Ra, Rb);
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "one period N = 12, mu = 1e4: default (%d steps) vs ck5 (%d steps) at rtol %g atol %g differ "
                        "by %.2e (tol %.0e); the period moved the state by %.2e\n",
                        (int)sa.steps, (int)sb.steps, (double)rtol, (double)atol, (double)d, (double)tol,
                        (double)MaxDiff(n, R0, Ra)));
  CHECK(d <= tol, "default and ck5 differ by %g over one period\n", (double)d);
  PetscCall(PetscFree3(R0, Ra, Rb));
  PetscCall(IntegratorDestroy(&a));
  PetscCall(IntegratorDestroy(&b));
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

/* (f) the same run twice (same and fresh integrator) is bitwise identical; (g) the frozen replay of the recorded
   steps reproduces the end state and is a smooth function of the start (second differences scale as eps^2). */
static PetscErrorCode TestDeterminismAndFrozen(const char *label, const char *const opts[], PetscReal frozen_tol)
{
  const PetscReal eps[3] = {1e-5, 5e-6, 2.5e-6};
  Filament        f;
  Integrator      a, b;
  PetscInt        n, nrec;
  PetscReal      *R0, *R1, *R2, *R3, *Rf, *Rp, *Rq, *v, T, d;

  PetscFunctionBeginUser;
  PetscCall(MakeFilament(12, 1e5, FILAMENT_FLOW_PERIODIC, 90, 1e-2, 2, &f));
  PetscCall(FilamentGetStateSize(f, &n));
  PetscCall(FilamentGetPeriod(f, &T));
  PetscCall(PetscMalloc4(n, &R0, n, &R1, n, &R2, n, &R3));
  PetscCall(PetscMalloc4(n, &Rf, n, &Rp, n, &Rq, n, &v));
  PetscCall(FilamentInitialState(f, R0));
  PetscCall(MakeIntegrator(f, opts, &a));
  PetscCall(MakeIntegrator(f, opts, &b));
  PetscCall(IntegratorIntegrate(a, 0, T, R0, R1));
  PetscCall(IntegratorIntegrate(a, 0, T, R0, R2));
  PetscCall(IntegratorIntegrate(b, 0, T, R0, R3));
  PetscCall(IntegratorGetRecordedSteps(b, &nrec));
  PetscCall(PetscPrintf(
      PETSC_COMM_SELF,
      "determinism %s (%d steps): repeat differs in %s bytes, fresh integrator in %s bytes (must be identical)\n",
      label, (int)nrec, memcmp(R1, R2, n * sizeof(PetscReal)) ? "some" : "no",
      memcmp(R1, R3, n * sizeof(PetscReal)) ? "some" : "no"));
  CHECK(!memcmp(R1, R2, n * sizeof(PetscReal)), "%s: the same run twice differs by %g\n", label,
        (double)MaxDiff(n, R1, R2));
  CHECK(!memcmp(R1, R3, n * sizeof(PetscReal)), "%s: a fresh integrator differs by %g\n", label,
        (double)MaxDiff(n, R1, R3));

  PetscCall(IntegratorIntegrateFrozen(b, R0, Rf));
  d = MaxDiff(n, Rf, R1);
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "frozen %s: replay of %d recorded steps differs from the adaptive run by %.2e (tol %.0e)%s\n",
                        label, (int)nrec, (double)d, (double)frozen_tol,
                        memcmp(Rf, R1, n * sizeof(PetscReal)) ? " (not bitwise identical)" : " (bitwise identical)"));
  CHECK(frozen_tol > 0 ? d <= frozen_tol : !memcmp(Rf, R1, n * sizeof(PetscReal)),
        "%s: frozen replay differs from the run by %g (tol %g)\n", label, (double)d, (double)frozen_tol);
  { /* smoothness: second difference F(x + 2e v) - 2 F(x + e v) + F(x) = O(e^2) for a smooth map */
    PetscReal sd[3], vmax = 0;
    for (PetscInt i = 0; i < n; i++) { /* a smooth bending direction, zero at bead 0 */
      const PetscReal s = (PetscReal)(i / 2) / (f->N - 1);
      v[i]              = (i % 2 ? 0.3 : 1.0) * s * s;
      vmax              = PetscMax(vmax, PetscAbsReal(v[i]));
    }
    for (PetscInt k = 0; k < 3; k++) {
      for (PetscInt i = 0; i < n; i++) Rp[i] = R0[i] + eps[k] * v[i];
      PetscCall(IntegratorIntegrateFrozen(b, Rp, Rq));
      for (PetscInt i = 0; i < n; i++) Rp[i] = R0[i] + 2 * eps[k] * v[i];
      PetscCall(IntegratorIntegrateFrozen(b, Rp, R2));
      sd[k] = 0;
      for (PetscInt i = 0; i < n; i++) sd[k] = PetscMax(sd[k], PetscAbsReal(R2[i] - 2 * Rq[i] + Rf[i]));
    }
    PetscCall(PetscPrintf(
        PETSC_COMM_SELF,
        "frozen %s: second differences at eps = %g, %g, %g: %.3e %.3e %.3e, ratios %.3f %.3f (smooth map: 4 +- 0.4)\n",
        label, (double)eps[0], (double)eps[1], (double)eps[2], (double)sd[0], (double)sd[1], (double)sd[2],
        (double)(sd[0] / sd[1]), (double)(sd[1] / sd[2])));
    CHECK(PetscAbsReal(sd[0] / sd[1] - 4) <= 0.4 && PetscAbsReal(sd[1] / sd[2] - 4) <= 0.4,
          "%s: frozen map not smooth: second-difference ratios %g %g\n", label, (double)(sd[0] / sd[1]),
          (double)(sd[1] / sd[2]));
    CHECK(MaxDiff(n, Rq, Rf) > 0, "%s: a perturbed start gives the same end state\n", label);
  }
  PetscCall(PetscFree4(R0, R1, R2, R3));
  PetscCall(PetscFree4(Rf, Rp, Rq, v));
  PetscCall(IntegratorDestroy(&a));
  PetscCall(IntegratorDestroy(&b));
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

/* (h) The default is rodas5p, and -integ_ts_type rosw alone selects RODASP (not PETSc's ra34pw2). */
static PetscErrorCode TestDescriptions(void)
{
  const char *const rosw[] = {"ts_type", "rosw", NULL};
  Filament          f;
  Integrator        in;
  char              desc[256];

  PetscFunctionBeginUser;
  PetscCall(MakeFilament(8, 1e5, FILAMENT_FLOW_PERIODIC, 90, 0.05, 1, &f));
  PetscCall(MakeIntegrator(f, NULL, &in));
  PetscCall(IntegratorGetDescription(in, desc, sizeof(desc)));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "description: default '%s'", desc));
  CHECK(strstr(desc, "rodas5p rtol 5e-11 atol 5e-11") == desc,
        "default integrator is '%s', expected rodas5p rtol 5e-11 atol 5e-11\n", desc);
  PetscCall(IntegratorDestroy(&in));
  PetscCall(MakeIntegrator(f, rosw, &in));
  PetscCall(IntegratorGetDescription(in, desc, sizeof(desc)));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, ", -integ_ts_type rosw '%s'\n", desc));
  CHECK(strstr(desc, "rosw rodasp") == desc, "-integ_ts_type rosw gives '%s', expected rosw rodasp\n", desc);
  PetscCall(IntegratorDestroy(&in));
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

/* (i) The TS's Jacobian against central differences of its right-hand side, in both frames (-integ_frame), at a bent
   chain, t = 1.3 and (corotating) theta = 0.7, every column including time and angle, each column's error relative
   to its largest entry; (j) in the corotating frame a straight chain stays straight to rounding over one period at
   N = 32, mu = 2.52e5, where the lab-frame step leaves the straight state by its truncation error
   (bench/straight_noise.sh); (k) a bent start over one period: both frames against a tight lab-frame reference, to
   their tolerance. */
static PetscErrorCode TestFrame(void)
{
  PetscFunctionBeginUser;
  for (PetscInt fr = 0; fr < 2; fr++) { /* (i) */
    const char *const opts[] = {"frame", IntegratorFrames[fr], NULL};
    Filament          f;
    Integrator        in;
    PetscInt          nx, n;
    PetscReal        *x, *xp, *yp, *ym, *J, worst = 0, worstcol = -1;

    PetscCall(MakeFilament(12, 1e6, FILAMENT_FLOW_PERIODIC, 70, 0.2, 2, &f));
    PetscCall(MakeIntegrator(f, opts, &in));
    PetscCall(IntegratorGetStateSize(in, &nx));
    PetscCall(FilamentGetStateSize(f, &n));
    CHECK(nx == n + 1 + fr, "(i) %s frame: state of %d entries, expected %d\n", IntegratorFrames[fr], (int)nx,
          (int)(n + 1 + fr));
    PetscCall(PetscMalloc5(nx, &x, nx, &xp, nx, &yp, nx, &ym, nx * nx, &J));
    PetscCall(FilamentInitialState(f, x));
    for (PetscInt i = 0; i < n; i++) x[i] += 0.01 * PetscSinReal(3.0 * i + 1); /* strained bonds too */
    x[n] = 1.3;
    if (fr) x[n + 1] = 0.7;
    PetscCall(IntegratorStateJacobian(in, x, J));
    for (PetscInt k = 0; k < nx; k++) {
      const PetscReal h = 1e-6 * (1 + PetscAbsReal(x[k]));
      PetscReal       err = 0, big = 0;
      PetscCall(PetscArraycpy(xp, x, nx));
      xp[k] = x[k] + h;
      PetscCall(IntegratorStateFunction(in, xp, yp));
      xp[k] = x[k] - h;
      PetscCall(IntegratorStateFunction(in, xp, ym));
      for (PetscInt i = 0; i < nx; i++) {
        err = PetscMax(err, PetscAbsReal((yp[i] - ym[i]) / (2 * h) - J[k * nx + i]));
        big = PetscMax(big, PetscAbsReal(J[k * nx + i]));
      }
      if (err / PetscMax(big, 1e-300) > worst) worst = err / PetscMax(big, 1e-300), worstcol = k;
    }
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "frame %-10s Jacobian (order %d) vs central differences of the RHS: worst column %d, error "
                          "%.2e of its largest entry (tol 1e-6)\n",
                          IntegratorFrames[fr], (int)nx, (int)worstcol, (double)worst));
    CHECK(worst <= 1e-6,
          "(i) %s frame: the Jacobian's column %d differs from central differences by %g of its largest entry\n",
          IntegratorFrames[fr], (int)worstcol, (double)worst);
    PetscCall(PetscFree5(x, xp, yp, ym, J));
    PetscCall(IntegratorDestroy(&in));
    PetscCall(FilamentDestroy(&f));
  }
  { /* (j) */
    Filament  f;
    PetscInt  n;
    PetscReal *R0, *R1, *kap, T, kmax[2] = {0, 0};
    PetscCall(MakeFilament(32, 2.52e5, FILAMENT_FLOW_PERIODIC, 90, 0, 1, &f));
    PetscCall(FilamentGetStateSize(f, &n));
    PetscCall(FilamentGetPeriod(f, &T));
    PetscCall(PetscMalloc3(n, &R0, n, &R1, f->N, &kap));
    PetscCall(FilamentInitialState(f, R0));
    for (PetscInt fr = 0; fr < 2; fr++) {
      const char *const opts[] = {"frame", IntegratorFrames[fr], "ts_rtol", "1e-9", "ts_atol", "1e-11", NULL};
      Integrator        in;
      PetscCall(MakeIntegrator(f, opts, &in));
      PetscCall(IntegratorIntegrate(in, 0, T, R0, R1));
      PetscCall(FilamentCurvature(f, R1, kap));
      for (PetscInt i = 0; i < f->N - 2; i++) kmax[fr] = PetscMax(kmax[fr], PetscAbsReal(kap[i]));
      PetscCall(IntegratorDestroy(&in));
    }
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "straight chain, N = 32, mu = 2.52e5, one period at rtol 1e-9: max |kappa| lab frame %.2e, "
                          "corotating %.2e (tol 1e-7)\n",
                          (double)kmax[0], (double)kmax[1]));
    CHECK(kmax[1] <= 1e-7, "(j) the straight chain bent in the corotating frame: max |kappa| %g\n", (double)kmax[1]);
    PetscCall(PetscFree3(R0, R1, kap));
    PetscCall(FilamentDestroy(&f));
  }
  { /* (k) */
    const char *const ref[] = {"ts_rtol", "1e-13", "ts_atol", "1e-13", NULL};
    Filament          f;
    Integrator        in;
    PetscInt          n;
    PetscReal        *R0, *R1, *Rref, T;
    PetscCall(MakeFilament(32, 8.4e5, FILAMENT_FLOW_PERIODIC, 90, 0.05, 2, &f));
    PetscCall(FilamentGetStateSize(f, &n));
    PetscCall(FilamentGetPeriod(f, &T));
    PetscCall(PetscMalloc3(n, &R0, n, &R1, n, &Rref));
    PetscCall(FilamentInitialState(f, R0));
    PetscCall(MakeIntegrator(f, ref, &in));
    PetscCall(IntegratorIntegrate(in, 0, T, R0, Rref));
    PetscCall(IntegratorDestroy(&in));
    for (PetscInt fr = 0; fr < 2; fr++) {
      const char *const opts[] = {"frame", IntegratorFrames[fr], "ts_rtol", "1e-9", "ts_atol", "1e-9", NULL};
      IntegratorStats   st;
      PetscReal         err;
      PetscCall(MakeIntegrator(f, opts, &in));
      PetscCall(IntegratorIntegrate(in, 0, T, R0, R1));
      PetscCall(IntegratorGetStats(in, &st));
      err = MaxDiff(n, R1, Rref);
      PetscCall(PetscPrintf(PETSC_COMM_SELF,
                            "bent chain, N = 32, mu = 8.4e5, one period at rtol = atol = 1e-9: %-10s frame %4d steps, "
                            "error %.2e L against lab rtol 1e-13 (tol 1e-6)\n",
                            IntegratorFrames[fr], (int)st.steps, (double)err));
      CHECK(err <= 1e-6, "(k) %s frame: one period differs from the reference by %g\n", IntegratorFrames[fr],
            (double)err);
      PetscCall(IntegratorDestroy(&in));
    }
    PetscCall(PetscFree3(R0, R1, Rref));
    PetscCall(FilamentDestroy(&f));
  }
  { /* (l) -integ_frame auto (the default): corotating for a planar filament in the periodic shear with the CPU step,
       lab for the other flows, in 3-D and with the device step; IntegratorSetFrame() sets the default, the option
       overrides it; the description names the corotating frame */
    struct {
      const char  *what;
      FilamentFlow flow;
      PetscInt     dim;
      const char  *opts[5];
      PetscBool    setlab;
      IntegratorFrame expect;
    } cs[] = {
        {"periodic, planar", FILAMENT_FLOW_PERIODIC, 2, {NULL}, PETSC_FALSE, INTEGRATOR_FRAME_COROTATING},
        {"steady", FILAMENT_FLOW_STEADY, 2, {NULL}, PETSC_FALSE, INTEGRATOR_FRAME_LAB},
        {"extension", FILAMENT_FLOW_EXTENSION, 2, {NULL}, PETSC_FALSE, INTEGRATOR_FRAME_LAB},
        {"none", FILAMENT_FLOW_NONE, 2, {NULL}, PETSC_FALSE, INTEGRATOR_FRAME_LAB},
        {"periodic, -dim 3", FILAMENT_FLOW_PERIODIC, 3, {NULL}, PETSC_FALSE, INTEGRATOR_FRAME_LAB},
        {"periodic, device step (emulated)",
         FILAMENT_FLOW_PERIODIC,
         2,
         {"jacobian_type", "cuda", "jacobian_emulate", "1", NULL},
         PETSC_FALSE,
         INTEGRATOR_FRAME_LAB},
        {"periodic, IntegratorSetFrame(lab)", FILAMENT_FLOW_PERIODIC, 2, {NULL}, PETSC_TRUE, INTEGRATOR_FRAME_LAB},
        {"periodic, set lab, -integ_frame corotating",
         FILAMENT_FLOW_PERIODIC,
         2,
         {"frame", "corotating", NULL},
         PETSC_TRUE,
         INTEGRATOR_FRAME_COROTATING},
        {"steady, -integ_frame corotating",
         FILAMENT_FLOW_STEADY,
         2,
         {"frame", "corotating", NULL},
         PETSC_FALSE,
         INTEGRATOR_FRAME_COROTATING},
    };
    for (size_t k = 0; k < sizeof(cs) / sizeof(cs[0]); k++) {
      Filament        f;
      Integrator      in;
      IntegratorFrame got;
      char            desc[256], key[64];

      PetscCall(FilamentCreate(PETSC_COMM_SELF, &f));
      PetscCall(FilamentSetBeads(f, 8, cs[k].dim));
      PetscCall(FilamentSetFlow(f, cs[k].flow));
      PetscCall(FilamentSetUp(f));
      for (PetscInt j = 0; cs[k].opts[j]; j += 2) {
        PetscCall(PetscSNPrintf(key, sizeof(key), "-integ_%s", cs[k].opts[j]));
        PetscCall(PetscOptionsSetValue(NULL, key, cs[k].opts[j + 1]));
      }
      PetscCall(IntegratorCreate(f, &in));
      if (cs[k].setlab) PetscCall(IntegratorSetFrame(in, INTEGRATOR_FRAME_LAB));
      PetscCall(IntegratorSetFromOptions(in));
      for (PetscInt j = 0; cs[k].opts[j]; j += 2) {
        PetscCall(PetscSNPrintf(key, sizeof(key), "-integ_%s", cs[k].opts[j]));
        PetscCall(PetscOptionsClearValue(NULL, key));
      }
      PetscCall(IntegratorGetFrame(in, &got));
      PetscCall(IntegratorGetDescription(in, desc, sizeof(desc)));
      PetscCall(
          PetscPrintf(PETSC_COMM_SELF, "frame auto: %-44s -> %-10s ('%s')\n", cs[k].what, IntegratorFrames[got], desc));
      CHECK(got == cs[k].expect, "(l) %s: frame %s, expected %s\n", cs[k].what, IntegratorFrames[got],
            IntegratorFrames[cs[k].expect]);
      CHECK((strstr(desc, ", corotating frame") != NULL) == (got == INTEGRATOR_FRAME_COROTATING),
            "(l) %s: the description '%s' does not say the frame\n", cs[k].what, desc);
      PetscCall(IntegratorDestroy(&in));
      PetscCall(FilamentDestroy(&f));
    }
  }
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  const char *const ck[]            = {"ts_type", "rk", "ts_rk_type", "ck5", NULL};
  const char *const rosw[]          = {"ts_type", "rosw", NULL};
  const char *const corot[]         = {"frame", "corotating", NULL};
  PetscInt          relaxN          = 16;
  PetscBool         relax_integrate = PETSC_TRUE, frozen_only = PETSC_FALSE;
  PetscReal         frozen_tol = 1e-13;

  PetscFunctionBeginUser;
  PetscCall(PetscInitialize(&argc, &argv, NULL, NULL));
  PetscOptionsBegin(PETSC_COMM_SELF, "test_", "test_integrator", "");
  PetscCall(PetscOptionsInt("-relax_N", "Beads of the relaxation test (256 compares C_1 with the reference 4714)", "",
                            relaxN, &relaxN, NULL));
  PetscCall(PetscOptionsBool("-relax_integrate", "Also integrate the relaxation (slow at large N)", "", relax_integrate,
                             &relax_integrate, NULL));
  PetscCall(PetscOptionsReal("-frozen_tol", "Tolerance of frozen replay vs adaptive run (0: bitwise)", "", frozen_tol,
                             &frozen_tol, NULL));
  PetscCall(PetscOptionsBool("-frozen_only", "Run only the determinism and frozen-replay tests", "", frozen_only,
                             &frozen_only, NULL));
  PetscOptionsEnd();
  if (!frozen_only) {
    PetscCall(TestRigidShear(FILAMENT_FLOW_STEADY));
    PetscCall(TestRigidShear(FILAMENT_FLOW_PERIODIC));
    PetscCall(TestOrders(1e5, 2, PETSC_FALSE));
    PetscCall(TestOrders(3e3, 0.5, PETSC_TRUE));
    PetscCall(TestRelaxation(relaxN, relax_integrate));
    PetscCall(TestCashKarpVsDefault());
    PetscCall(TestFrame());
  }
  PetscCall(TestDescriptions());
  PetscCall(TestDeterminismAndFrozen("rodas5p (default)", NULL, frozen_tol));
  PetscCall(TestDeterminismAndFrozen("rosw rodasp", rosw, frozen_tol));
  PetscCall(TestDeterminismAndFrozen("ck5", ck, frozen_tol));
  PetscCall(TestDeterminismAndFrozen("rodas5p corotating", corot, frozen_tol));
  if (failures) PetscCall(PetscPrintf(PETSC_COMM_SELF, "test_integrator: %d FAILURES\n", (int)failures));
  else PetscCall(PetscPrintf(PETSC_COMM_SELF, "test_integrator: all checks passed\n"));
  PetscCall(PetscFinalize());
  return failures ? 1 : 0;
}

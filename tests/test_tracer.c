/* Unit tests of the tracers: the Eulerian velocity against an independent stokeslet sum (paper eq. Green, tensor
   built explicitly), its continuity at a bead surface, its far-field decay exponent (1/r with a net force, 1/r^2 for
   the force-free filament), the observed convergence order of the RK4 + Hermite stepper on a prescribed filament
   motion, and of tracers riding on the real integrator (fixed steps) through the step monitor. */
#include <tracer.h>

#include "check.h"

static PetscErrorCode MakeFilament(PetscInt N, PetscInt dim, PetscReal mu, Filament *f)
{
  PetscFunctionBeginUser;
  PetscCall(FilamentCreate(PETSC_COMM_SELF, f));
  PetscCall(FilamentSetBeads(*f, N, dim));
  PetscCall(FilamentSetParameters(*f, mu, 1.5, 16, 1));
  PetscCall(FilamentSetFlow(*f, FILAMENT_FLOW_PERIODIC));
  PetscCall(FilamentSetUp(*f));
  PetscFunctionReturn(0);
}

/* A bent, slightly stretched, in 3-D also twisted, shape: forces from bending and stretching both non-zero. */
static void BentShape(PetscInt N, PetscInt dim, PetscReal R[])
{
  const PetscReal a = 1.0 / (N - 1);
  PetscReal       phi = 0.3, x = 0.1, y = -0.2, z = 0;
  for (PetscInt i = 0; i < N; i++) {
    R[i * dim]     = x;
    R[i * dim + 1] = y;
    if (dim == 3) R[i * dim + 2] = z;
    phi += 2.5 * a * PetscSinReal(3.0 * i / N + 0.4);
    x += 1.01 * a * PetscCosReal(phi);
    y += 1.01 * a * PetscSinReal(phi);
    z += 0.2 * a * PetscCosReal(5.0 * i / N);
  }
}

/* The paper's G with 8 pi eta = 1 written out as a tensor, mu0 = 1/(3 pi eta d) inside a bead. */
static void GreenTensor(const PetscReal r[3], PetscReal d, PetscReal G[9])
{
  const PetscReal eta = 1 / (8 * PETSC_PI), R = PetscSqrtReal(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  for (PetscInt a = 0; a < 3; a++)
    for (PetscInt b = 0; b < 3; b++) {
      const PetscReal del = a == b ? 1 : 0, rr = r[a] * r[b] / (R * R);
      G[3 * a + b] = R < d / 2 ? del / (3 * PETSC_PI * eta * d)
                               : 1 / (8 * PETSC_PI * eta * R) * (del + rr + d * d / (4 * R * R) * (del / 3 - rr));
    }
}

static void DirectSum(PetscInt N, PetscInt dim, PetscReal d, const PetscReal R[], const PetscReal F[],
                      const PetscReal X[3], PetscReal U[3])
{
  U[0] = U[1] = U[2] = 0;
  for (PetscInt i = 0; i < N; i++) {
    PetscReal r[3], Fi[3] = {0, 0, 0}, G[9];
    for (PetscInt c = 0; c < 3; c++) r[c] = X[c] - (c < dim ? R[i * dim + c] : 0);
    for (PetscInt c = 0; c < dim; c++) Fi[c] = F[i * dim + c];
    GreenTensor(r, d, G);
    for (PetscInt a = 0; a < 3; a++)
      for (PetscInt b = 0; b < 3; b++) U[a] += G[3 * a + b] * Fi[b];
  }
}

/* (1) TracerVelocity = sin(sigma t) y x_hat + direct sum, relative 1e-13, at random points, points inside beads
   (0.3 d from a centre) and just outside (0.6 d, 1.5 d); (2) continuity at R = d/2: |U(+) - U(-)| <= 1e-6 |U|;
   (3) for a planar filament, mirror symmetry in z (bitwise) and no out-of-plane velocity in its plane. */
static PetscErrorCode TestVelocity(PetscInt dim)
{
  const PetscInt  N = 16, np = 43; /* not a multiple of the kernel's 4 lanes */
  const PetscReal t = 0.7, tol = 1e-13;
  Filament        f;
  Tracer          tr;
  PetscRandom     rnd;
  PetscReal      *R, *F, X[3 * 43], U[3 * 43], a, d, err = 0, umax = 0, sigma;

  PetscFunctionBeginUser;
  PetscCall(MakeFilament(N, dim, 1e3, &f));
  PetscCall(FilamentGetGeometry(f, &a, &d));
  PetscCall(FilamentGetParameters(f, NULL, &sigma, NULL, NULL));
  PetscCall(TracerCreate(f, &tr));
  PetscCall(PetscMalloc2(N * dim, &R, N * dim, &F));
  BentShape(N, dim, R);
  PetscCall(FilamentForces(f, R, F));
  PetscCall(PetscRandomCreate(PETSC_COMM_SELF, &rnd));
  PetscCall(PetscRandomSetInterval(rnd, -1, 1.5));
  PetscCall(PetscRandomSetSeed(rnd, 7));
  PetscCall(PetscRandomSeed(rnd));
  for (PetscInt p = 0; p < np; p++) {
    PetscReal v[3];
    for (PetscInt c = 0; c < 3; c++) PetscCall(PetscRandomGetValueReal(rnd, &v[c]));
    if (p < 33) {
      for (PetscInt c = 0; c < 3; c++) X[3 * p + c] = v[c] * (c == 2 ? 0.3 : 1);
    } else { /* near bead p - 28 */
      const PetscReal fr[] = {0.3, 0.6, 1.5}, nv = PetscSqrtReal(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      for (PetscInt c = 0; c < 3; c++) X[3 * p + c] = (c < dim ? R[(p - 28) * dim + c] : 0) + fr[p % 3] * d * v[c] / nv;
    }
  }
  PetscCall(TracerVelocity(tr, t, R, np, X, U));
  for (PetscInt p = 0; p < np; p++) {
    PetscReal Ud[3];
    DirectSum(N, dim, d, R, F, &X[3 * p], Ud);
    Ud[0] += PetscSinReal(sigma * t) * X[3 * p + 1];
    for (PetscInt c = 0; c < 3; c++) {
      err  = PetscMax(err, PetscAbsReal(U[3 * p + c] - Ud[c]));
      umax = PetscMax(umax, PetscAbsReal(Ud[c]));
    }
  }
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "velocity dim %" PetscInt_FMT ": max |U - direct sum| = %.2e, max |U| = %.2e (rel tol %.0e)\n",
                        dim, (double)err, (double)umax, (double)tol));
  CHECK(err <= tol * umax,
        "dim %" PetscInt_FMT ": TracerVelocity differs from the direct stokeslet sum by %g (tol %g)\n", dim,
        (double)err, (double)(tol * umax));
  { /* continuity across the surface of bead 5 */
    PetscReal Xp[6], Up[6], jump, mag, e[3] = {0.48, -0.6, 0.64};
    for (PetscInt s = 0; s < 2; s++)
      for (PetscInt c = 0; c < 3; c++)
        Xp[3 * s + c] = (c < dim ? R[5 * dim + c] : 0) + 0.5 * d * (1 + (s ? -1e-9 : 1e-9)) * e[c];
    PetscCall(TracerDisturbance(tr, R, F, 2, Xp, Up));
    jump = PetscSqrtReal(PetscSqr(Up[0] - Up[3]) + PetscSqr(Up[1] - Up[4]) + PetscSqr(Up[2] - Up[5]));
    mag  = PetscSqrtReal(PetscSqr(Up[0]) + PetscSqr(Up[1]) + PetscSqr(Up[2]));
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "velocity dim %" PetscInt_FMT
                          ": jump across a bead surface (R = d/2 +- 1e-9) %.2e of |U| %.2e (tol 1e-6 |U|)\n",
                          dim, (double)jump, (double)mag));
    CHECK(jump <= 1e-6 * mag, "dim %" PetscInt_FMT ": velocity jumps by %g across a bead surface\n", dim, (double)jump);
  }
  if (dim == 2) { /* a planar filament: u_x, u_y even and u_z odd under z -> -z, bitwise; u_z = 0 at z = 0 exactly */
    PetscReal Xm[3 * 43], Um[3 * 43], U0[3], X0[3] = {X[0], X[1], 0};
    PetscBool mirror = PETSC_TRUE;
    for (PetscInt p = 0; p < np; p++)
      for (PetscInt c = 0; c < 3; c++) Xm[3 * p + c] = c == 2 ? -X[3 * p + c] : X[3 * p + c];
    PetscCall(TracerVelocity(tr, t, R, np, Xm, Um));
    PetscCall(TracerVelocity(tr, t, R, 1, X0, U0));
    for (PetscInt p = 0; p < np; p++)
      mirror = mirror && Um[3 * p] == U[3 * p] && Um[3 * p + 1] == U[3 * p + 1] && Um[3 * p + 2] == -U[3 * p + 2];
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "velocity dim 2: mirror z -> -z %s, u_z at z = 0: %g\n",
                          mirror ? "exact" : "BROKEN", (double)U0[2]));
    CHECK(mirror && U0[2] == 0,
          "planar filament: the velocity is not mirror symmetric in z (bitwise) or u_z != 0 in the plane\n");
  }
  PetscCall(PetscRandomDestroy(&rnd));
  PetscCall(PetscFree2(R, F));
  PetscCall(TracerDestroy(&tr));
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

/* Far field: mean |u| over 6 directions at r = 100..1600 L from the centre of mass; the fitted exponent is -1 with a
   net force (each bead's force plus 0.1 max|F| x_hat), -2 for the force-free filament (sum F = 0 and sum R x F = 0:
   a force dipole); tolerance 0.02 on the exponent. */
static PetscErrorCode TestFarField(void)
{
  const PetscInt  N = 24, dim = 2, nr = 5, ndir = 6;
  const PetscReal dirs[6][3] = {
    {1, 0.2, 0.1},
    {-0.3, 1, 0.2},
    {0.5, -0.7, 0.5},
    {0.1, 0.3, -1},
    {-0.8, -0.4, 0.3},
    {0.6, 0.6, 0.6}
  };
  Filament  f;
  Tracer    tr;
  PetscReal R[24 * 2], F[24 * 2], Fn[24 * 2], c[3] = {0, 0, 0}, sum[2] = {0, 0}, fmax = 0, slope[2];

  PetscFunctionBeginUser;
  PetscCall(MakeFilament(N, dim, 1e3, &f));
  PetscCall(TracerCreate(f, &tr));
  BentShape(N, dim, R);
  PetscCall(FilamentForces(f, R, F));
  for (PetscInt i = 0; i < N; i++)
    for (PetscInt k = 0; k < dim; k++) {
      c[k] += R[i * dim + k] / N;
      sum[k] += F[i * dim + k];
      fmax = PetscMax(fmax, PetscAbsReal(F[i * dim + k]));
    }
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "far field: |sum F| = %.2e (max |F_i| %.2e)\n",
                        (double)PetscSqrtReal(sum[0] * sum[0] + sum[1] * sum[1]), (double)fmax));
  CHECK(PetscSqrtReal(sum[0] * sum[0] + sum[1] * sum[1]) <= 1e-12 * N * fmax,
        "the filament's forces do not sum to zero\n");
  for (PetscInt i = 0; i < N; i++) {
    Fn[i * dim]     = F[i * dim] + 0.1 * fmax;
    Fn[i * dim + 1] = F[i * dim + 1];
  }
  for (PetscInt kind = 0; kind < 2; kind++) {
    PetscReal lr[5], lu[5], sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (PetscInt k = 0; k < nr; k++) {
      const PetscReal r = 100 * PetscPowReal(2.0, k);
      PetscReal       m = 0;
      for (PetscInt j = 0; j < ndir; j++) {
        const PetscReal nd = PetscSqrtReal(dirs[j][0] * dirs[j][0] + dirs[j][1] * dirs[j][1] + dirs[j][2] * dirs[j][2]);
        PetscReal       X[3], U[3];
        for (PetscInt q = 0; q < 3; q++) X[q] = c[q] + r * dirs[j][q] / nd;
        PetscCall(TracerDisturbance(tr, R, kind ? Fn : F, 1, X, U));
        m += PetscSqrtReal(U[0] * U[0] + U[1] * U[1] + U[2] * U[2]) / ndir;
      }
      lr[k] = PetscLogReal(r);
      lu[k] = PetscLogReal(m);
    }
    for (PetscInt k = 0; k < nr; k++) {
      sx += lr[k];
      sy += lu[k];
      sxx += lr[k] * lr[k];
      sxy += lr[k] * lu[k];
    }
    slope[kind] = (nr * sxy - sx * sy) / (nr * sxx - sx * sx);
  }
  PetscCall(
      PetscPrintf(PETSC_COMM_SELF,
                  "far field: |u| ~ r^%.4f force-free (expected -2), r^%.4f with a net force (expected -1), tol 0.02\n",
                  (double)slope[0], (double)slope[1]));
  CHECK(PetscAbsReal(slope[0] + 2) <= 0.02, "force-free far field decays as r^%g, expected r^-2\n", (double)slope[0]);
  CHECK(PetscAbsReal(slope[1] + 1) <= 0.02, "far field with a net force decays as r^%g, expected r^-1\n",
        (double)slope[1]);
  PetscCall(TracerDestroy(&tr));
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

/* Prescribed motion: the bent shape breathing (1 + 0.01 sin 2t), rocking by 0.3 sin t and translating;
   V = dR/dt exact. */
static void Motion(PetscInt N, const PetscReal B[], PetscReal t, PetscReal R[], PetscReal V[])
{
  const PetscReal s = 1 + 0.01 * PetscSinReal(2 * t), ds = 0.02 * PetscCosReal(2 * t);
  const PetscReal th = 0.3 * PetscSinReal(t), dth = 0.3 * PetscCosReal(t);
  const PetscReal cx = 0.1 * PetscSinReal(t), cy = 0.05 * PetscCosReal(1.3 * t), dcx = 0.1 * PetscCosReal(t),
                  dcy = -0.065 * PetscSinReal(1.3 * t);
  const PetscReal C = PetscCosReal(th), S = PetscSinReal(th);
  for (PetscInt i = 0; i < N; i++) {
    const PetscReal x = B[2 * i], y = B[2 * i + 1];
    R[2 * i]     = cx + s * (C * x - S * y);
    R[2 * i + 1] = cy + s * (S * x + C * y);
    V[2 * i]     = dcx + ds * (C * x - S * y) + s * dth * (-S * x - C * y);
    V[2 * i + 1] = dcy + ds * (S * x + C * y) + s * dth * (C * x - S * y);
  }
}

static PetscErrorCode RunPrescribed(Filament f, Tracer tr, const PetscReal B[], PetscInt np, const PetscReal X0[],
                                    PetscInt nsteps, PetscReal t1, PetscReal X1[])
{
  PetscInt        N, dim;
  PetscReal      *R0, *V0, *R1, *V1;
  const PetscReal *X;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetBeads(f, &N, &dim));
  PetscCall(PetscMalloc4(2 * N, &R0, 2 * N, &V0, 2 * N, &R1, 2 * N, &V1));
  PetscCall(TracerSetPoints(tr, np, X0));
  for (PetscInt k = 0; k < nsteps; k++) {
    const PetscReal ta = t1 * k / nsteps, tb = t1 * (k + 1) / nsteps;
    Motion(N, B, ta, R0, V0);
    Motion(N, B, tb, R1, V1);
    PetscCall(TracerAdvance(tr, ta, R0, V0, tb, R1, V1));
  }
  PetscCall(TracerGetPoints(tr, NULL, &X));
  PetscCall(PetscArraycpy(X1, X, 3 * np));
  PetscCall(PetscFree4(R0, V0, R1, V1));
  PetscFunctionReturn(0);
}

static PetscReal MaxDiff(PetscInt n, const PetscReal *x, const PetscReal *y)
{
  PetscReal m = 0;
  for (PetscInt i = 0; i < n; i++) m = PetscMax(m, PetscAbsReal(x[i] - y[i]));
  return m;
}

/* Observed order of TracerAdvance over [0, 2] with 20, 40, 80, 160 steps against 5120 steps: every ratio gives
   an order in [3.6, 4.4] (RK4 with an O(h^4) filament interpolant: global order 4). mu = 2000 so that the
   filament's own flow is comparable with the background shear. */
static PetscErrorCode TestOrderPrescribed(void)
{
  const PetscInt  N = 16, np = 12, ns[] = {20, 40, 80, 160}, nref = 5120;
  const PetscReal t1 = 2;
  Filament        f;
  Tracer          tr;
  PetscReal       B[32], X0[36], Xr[36], Xn[36], err[4], R0[32], V0[32], U[36], umax = 0, udist = 0;

  PetscFunctionBeginUser;
  PetscCall(MakeFilament(N, 2, 2000, &f));
  PetscCall(TracerCreate(f, &tr));
  BentShape(N, 2, B);
  /* off bead p + 2 along the local normal, 0.08 .. 0.3 L, on the side no tracer crosses the filament from: a tracer
     that passes through a bead meets the kernel's switch to mu0 I at R = d/2, where the velocity is only continuous */
  for (PetscInt p = 0; p < np; p++) {
    const PetscInt  i = p + 2;
    const PetscReal bx = B[2 * i + 2] - B[2 * i - 2], by = B[2 * i + 3] - B[2 * i - 1],
                    nb  = PetscSqrtReal(bx * bx + by * by);
    const PetscReal off = 0.08 + 0.02 * p;
    X0[3 * p]     = B[2 * i] - off * by / nb;
    X0[3 * p + 1] = B[2 * i + 1] + off * bx / nb;
    X0[3 * p + 2] = p % 3 == 0 ? 0.05 : 0;
  }
  Motion(N, B, 0, R0, V0);
  PetscCall(TracerVelocity(tr, 0.5, R0, np, X0, U));
  { /* the filament's part of the velocity must matter, or the test only checks RK4 on the background flow */
    PetscReal F[32], Ud[36];
    PetscCall(FilamentForces(f, R0, F));
    PetscCall(TracerDisturbance(tr, R0, F, np, X0, Ud));
    for (PetscInt k = 0; k < 3 * np; k++) {
      umax  = PetscMax(umax, PetscAbsReal(U[k]));
      udist = PetscMax(udist, PetscAbsReal(Ud[k]));
    }
  }
  PetscCall(RunPrescribed(f, tr, B, np, X0, nref, t1, Xr));
  for (PetscInt k = 0; k < 4; k++) {
    PetscCall(RunPrescribed(f, tr, B, np, X0, ns[k], t1, Xn));
    err[k] = MaxDiff(3 * np, Xn, Xr);
  }
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "order (prescribed motion, disturbance %.2e of max |U| %.2e): steps 20 40 80 160 errors %.3e "
                        "%.3e %.3e %.3e orders",
                        (double)udist, (double)umax, (double)err[0], (double)err[1], (double)err[2], (double)err[3]));
  CHECK(udist >= 0.1 * umax,
        "the filament's disturbance (%g) is too weak against the background (%g) for the test to mean anything\n",
        (double)udist, (double)umax);
  for (PetscInt k = 0; k < 3; k++) {
    const PetscReal p = PetscLog2Real(err[k] / err[k + 1]);
    PetscCall(PetscPrintf(PETSC_COMM_SELF, " %.3f", (double)p));
    CHECK(p >= 3.6 && p <= 4.4,
          "observed order %g between %" PetscInt_FMT " and %" PetscInt_FMT " steps, expected 4 (in [3.6, 4.4])\n",
          (double)p, ns[k], ns[k + 1]);
  }
  PetscCall(PetscPrintf(PETSC_COMM_SELF, " (expected 4, tol [3.6, 4.4])\n"));
  PetscCall(TracerDestroy(&tr));
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

/* Tracers riding on the integrator (step monitor): fixed steps of T/16/n (-integ_ts_adapt_type none) for n = 4, 8,
   16 against n = 128; filament and tracers both carry O(h^4) errors, so every observed order is >= 3.5. */
static PetscErrorCode TestOrderIntegrator(void)
{
  const PetscInt ns[] = {4, 8, 16}, nref = 128;
  Filament       f;
  PetscReal      T, err[3], *Xr = NULL, *R0, *R1;
  PetscInt       n, np = 0;

  PetscFunctionBeginUser;
  PetscCall(MakeFilament(16, 2, 3e4, &f));
  PetscCall(FilamentGetPeriod(f, &T));
  PetscCall(FilamentGetStateSize(f, &n));
  PetscCall(PetscMalloc2(n, &R0, n, &R1));
  for (PetscInt k = -1; k < 3; k++) {
    const PetscInt   steps = k < 0 ? nref : ns[k];
    char             dt[64];
    Integrator       in;
    Tracer           tr;
    const PetscReal *X;
    PetscReal        B[32];
    const char      *opts[] = {"-integ_ts_adapt_type",
                               "none",
                               "-integ_dt0",
                               dt,
                               "-tracers_circles",
                               "3",
                               "-tracers_per_circle",
                               "8",
                               "-tracers_radius_min",
                               "0.1",
                               "-tracers_radius_max",
                               "0.6",
                               NULL};
    PetscCall(PetscSNPrintf(dt, sizeof(dt), "%.17g", (double)(T / 16 / steps)));
    for (PetscInt o = 0; opts[o]; o += 2) PetscCall(PetscOptionsSetValue(NULL, opts[o], opts[o + 1]));
    PetscCall(IntegratorCreate(f, &in));
    PetscCall(IntegratorSetFromOptions(in));
    PetscCall(TracerCreate(f, &tr));
    PetscCall(TracerSetFromOptions(tr));
    for (PetscInt o = 0; opts[o]; o += 2) {
      PetscBool used;
      PetscCall(PetscOptionsUsed(NULL, opts[o] + 1, &used));
      CHECK(used, "option %s %s was never used\n", opts[o], opts[o + 1]);
      PetscCall(PetscOptionsClearValue(NULL, opts[o]));
    }
    BentShape(16, 2, B);
    for (PetscInt i = 0; i < n; i++) R0[i] = B[i];
    PetscCall(TracerAttach(tr, in));
    PetscCall(TracerBegin(tr, T / 8, R0));
    PetscCall(TracerRelease(tr, T / 8, R0));
    PetscCall(IntegratorIntegrate(in, T / 8, T / 8 + T / 16, R0, R1));
    PetscCall(TracerGetPoints(tr, &np, &X));
    if (k < 0) {
      PetscCall(PetscMalloc1(3 * np, &Xr));
      PetscCall(PetscArraycpy(Xr, X, 3 * np));
    } else err[k] = MaxDiff(3 * np, X, Xr);
    PetscCall(TracerDestroy(&tr));
    PetscCall(IntegratorDestroy(&in));
  }
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "order (tracers on fixed-step rodasp, %" PetscInt_FMT
                        " tracers): steps 4 8 16 errors %.3e %.3e %.3e orders",
                        np, (double)err[0], (double)err[1], (double)err[2]));
  for (PetscInt k = 0; k < 2; k++) {
    const PetscReal p = PetscLog2Real(err[k] / err[k + 1]);
    PetscCall(PetscPrintf(PETSC_COMM_SELF, " %.3f", (double)p));
    CHECK(p >= 3.5,
          "observed order %g of tracers on the integrator between %" PetscInt_FMT " and %" PetscInt_FMT
          " steps, expected >= 3.5\n",
          (double)p, ns[k], ns[k + 1]);
  }
  PetscCall(PetscPrintf(PETSC_COMM_SELF, " (expected >= 3.5)\n"));
  PetscCall(PetscFree(Xr));
  PetscCall(PetscFree2(R0, R1));
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  PetscFunctionBeginUser;
  PetscCall(PetscInitialize(&argc, &argv, NULL, NULL));
  PetscCall(TestVelocity(2));
  PetscCall(TestVelocity(3));
  PetscCall(TestFarField());
  PetscCall(TestOrderPrescribed());
  PetscCall(TestOrderIntegrator());
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "test_tracer: %s\n", failures ? "FAILED" : "OK"));
  PetscCall(PetscFinalize());
  return failures ? 1 : 0;
}

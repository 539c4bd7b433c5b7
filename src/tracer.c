/* Tracer: passive tracers and an Eulerian velocity probe in the flow of the filament (paper Sec. III D, eq. Green).
   Tracers are advanced once per accepted filament step by classical RK4; the filament at the stage times comes
   from the cubic Hermite interpolant of the step (positions and FilamentVelocity at both ends), which is
   O(h^4) accurate, so the tracer positions are 4th-order consistent with the filament's steps. */
#include <tracer.h>
#include <private/options.h>

struct _p_Tracer {
  Filament  fil;
  PetscInt  N, dim, n;    /* filament beads, dimension, state size */
  PetscReal a, d, mu0, T; /* bond length, bead diameter, self mobility 1/(3 pi eta d), period */
  /* options */
  PetscInt  circles, per_circle, start_period, probe_rate;
  PetscReal rmin, rmax, z, center[2], probe[3];
  PetscBool center_set, probe_set, active;
  /* tracers */
  PetscInt   np;
  PetscReal *X, *radius; /* np x 3 positions, np initial radii */
  PetscBool  released;
  PetscReal  t_release;
  /* output: the rows recorded since the release (or the restart), the probe samples on the grid j T/probe_rate */
  PetscInt  rows, prows, pnext;
  IOStream  st;                                /* where the rows go (TracerSetStream) */
  PetscInt  id_pt, id_pv, id_t, id_x, id_r;    /* its tables: probe time, velocity; time, positions, initial radius */
  PetscBool radius_written;
  /* work */
  PetscReal *Rm, *F0, *Fm, *F1, *V0, *V1, *Rc, tc; /* Rc, V1, tc: cache of the last step end */
  PetscBool  cache;
  PetscReal *k1, *k2, *k3, *k4, *Xs;
  PetscReal *soa; /* 6 N: x, y, z of the beads, then of the forces */
  PetscInt   wcap;
  /* cost */
  PetscInt       steps;
  PetscLogDouble seconds;
  PetscLogEvent  ev_step;
};

PetscErrorCode TracerCreate(Filament fil, Tracer *tracer)
{
  Tracer tr;

  PetscFunctionBeginUser;
  PetscCall(PetscCalloc1(1, &tr));
  tr->fil          = fil;
  tr->circles      = 0;
  tr->per_circle   = 64;
  tr->rmin         = 0.1;
  tr->rmax         = 1.0;
  tr->start_period = 0;
  tr->probe_rate   = 64;
  PetscCall(PetscLogEventRegister("TracerStep", TS_CLASSID, &tr->ev_step));
  *tracer = tr;
  PetscFunctionReturn(0);
}

static PetscErrorCode TracerSetUpFilament(Tracer tr)
{
  PetscFunctionBeginUser;
  PetscCall(FilamentSetUp(tr->fil));
  PetscCall(FilamentGetBeads(tr->fil, &tr->N, &tr->dim));
  PetscCall(FilamentGetStateSize(tr->fil, &tr->n));
  PetscCall(FilamentGetGeometry(tr->fil, &tr->a, &tr->d));
  PetscCall(FilamentGetPeriod(tr->fil, &tr->T));
  tr->mu0 = 8.0 / (3.0 * tr->d); /* 1/(3 pi eta d) with 8 pi eta = 1 */
  if (!tr->Rm) {
    PetscCall(PetscMalloc7(tr->n, &tr->Rm, tr->n, &tr->F0, tr->n, &tr->Fm, tr->n, &tr->F1, tr->n, &tr->V0, tr->n,
                           &tr->V1, tr->n, &tr->Rc));
    PetscCall(PetscMalloc1(6 * tr->N, &tr->soa));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode TracerSetFromOptions(Tracer tr)
{
  PetscReal center[2] = {0, 0}, probe[3];
  PetscInt  nc = 2, npr = 3;

  PetscFunctionBeginUser;
  PetscCall(TracerSetUpFilament(tr));
  probe[0] = 0;
  probe[1] = 0.5;
  probe[2] = 2 * tr->d;
  PetscOptionsBegin(PETSC_COMM_SELF, "tracers_", "Passive tracers and velocity probe (paper Sec. III D)", "Tracer");
  PetscCall(OFOptionsInt("-circles", "Concentric circles of tracers in the x-y plane (0: no tracers; <= 10000)", "",
                         tr->circles, &tr->circles, NULL));
  PetscCall(OFOptionsInt("-per_circle", "Tracers per circle (>= 1)", "", tr->per_circle, &tr->per_circle, NULL));
  PetscCall(
      OFOptionsReal("-radius_min", "Radius of the innermost circle, units of L (> 0)", "", tr->rmin, &tr->rmin, NULL));
  PetscCall(OFOptionsReal("-radius_max", "Radius of the outermost circle, units of L (>= -tracers_radius_min)", "",
                          tr->rmax, &tr->rmax, NULL));
  PetscCall(OFOptionsInt("-start_period", "Release the tracers after this many periods of the run (>= 0, < -periods)",
                         "", tr->start_period, &tr->start_period, NULL));
  PetscCall(OFOptionsRealArray("-center",
                               "Centre x,y of the circles (default: the filament's centre of mass at the release)", "",
                               center, &nc, &tr->center_set));
  PetscCall(OFOptionsReal("-z", "Height of the plane of the circles above the filament's centre of mass, units of L",
                          "", tr->z, &tr->z, NULL));
  PetscCall(OFOptionsRealArray("-probe",
                               "Eulerian probe point x,y,z for the velocity phase portrait (default 0,L/2,2d)", "",
                               probe, &npr, &tr->probe_set));
  PetscCall(OFOptionsInt("-probe_rate", "Probe samples per period (>= 1)", "", tr->probe_rate, &tr->probe_rate, NULL));
  PetscOptionsEnd();
  PetscCheck(tr->circles >= 0 && tr->circles <= 10000, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-tracers_circles %" PetscInt_FMT ": must be in [0, 10000] (0: no tracers)", tr->circles);
  PetscCheck(tr->per_circle >= 1 && tr->per_circle <= 1000000, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-tracers_per_circle %" PetscInt_FMT ": must be in [1, 1000000]", tr->per_circle);
  PetscCheck(tr->circles * tr->per_circle <= 1000000, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-tracers_circles %" PetscInt_FMT " x -tracers_per_circle %" PetscInt_FMT ": at most 1000000 tracers",
             tr->circles, tr->per_circle);
  PetscCheck(tr->rmin > 0 && PetscIsNormalReal(tr->rmin), PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-tracers_radius_min %g: must be a finite number > 0", (double)tr->rmin);
  PetscCheck(tr->rmax >= tr->rmin && PetscIsNormalReal(tr->rmax), PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-tracers_radius_max %g: must be finite and >= -tracers_radius_min %g", (double)tr->rmax,
             (double)tr->rmin);
  PetscCheck(tr->start_period >= 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-tracers_start_period %" PetscInt_FMT ": must be >= 0", tr->start_period);
  PetscCheck(!tr->center_set || (nc == 2 && !PetscIsInfOrNanReal(center[0]) && !PetscIsInfOrNanReal(center[1])),
             PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-tracers_center: needs 2 finite values x,y (got %" PetscInt_FMT ")", nc);
  PetscCheck(!PetscIsInfOrNanReal(tr->z), PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-tracers_z %g: must be finite",
             (double)tr->z);
  PetscCheck(!tr->probe_set || (npr == 3 && !PetscIsInfOrNanReal(probe[0]) && !PetscIsInfOrNanReal(probe[1]) &&
                                !PetscIsInfOrNanReal(probe[2])),
             PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-tracers_probe: needs 3 finite values x,y,z (got %" PetscInt_FMT ")", npr);
  PetscCheck(tr->probe_rate >= 1 && tr->probe_rate <= 100000, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-tracers_probe_rate %" PetscInt_FMT ": must be in [1, 100000]", tr->probe_rate);
  tr->center[0] = center[0];
  tr->center[1] = center[1];
  for (PetscInt c = 0; c < 3; c++) tr->probe[c] = probe[c];
  tr->active = tr->circles > 0 || tr->probe_set ? PETSC_TRUE : PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode TracerIsActive(Tracer tr, PetscBool *active)
{
  PetscFunctionBeginUser;
  *active = tr->active;
  PetscFunctionReturn(0);
}

PetscErrorCode TracerGetStartPeriod(Tracer tr, PetscInt *p)
{
  PetscFunctionBeginUser;
  *p = tr->start_period;
  PetscFunctionReturn(0);
}

PetscErrorCode TracerView(Tracer tr, PetscViewer v)
{
  PetscFunctionBeginUser;
  if (!tr->active) PetscFunctionReturn(0);
  if (tr->circles)
    PetscCall(PetscViewerASCIIPrintf(v,
                                     "Tracers: %" PetscInt_FMT " circles x %" PetscInt_FMT " = %" PetscInt_FMT
                                     ", radii %g..%g, released after %" PetscInt_FMT
                                     " periods, plane z %+g; RK4 per filament step (cubic Hermite filament)\n",
                                     tr->circles, tr->per_circle, tr->circles * tr->per_circle, (double)tr->rmin,
                                     (double)tr->rmax, tr->start_period, (double)tr->z));
  PetscCall(PetscViewerASCIIPrintf(v, "Velocity probe at (%g, %g, %g), %" PetscInt_FMT " samples per period\n",
                                   (double)tr->probe[0], (double)tr->probe[1], (double)tr->probe[2], tr->probe_rate));
  PetscFunctionReturn(0);
}

PetscErrorCode TracerDestroy(Tracer *tracer)
{
  Tracer tr = *tracer;

  PetscFunctionBeginUser;
  if (!tr) PetscFunctionReturn(0);
  PetscCall(PetscFree7(tr->Rm, tr->F0, tr->Fm, tr->F1, tr->V0, tr->V1, tr->Rc));
  PetscCall(PetscFree(tr->soa));
  PetscCall(PetscFree5(tr->k1, tr->k2, tr->k3, tr->k4, tr->Xs));
  PetscCall(PetscFree2(tr->X, tr->radius));
  PetscCall(PetscFree(tr));
  *tracer = NULL;
  PetscFunctionReturn(0);
}

/* ---------------------------------------------------------------- velocity */

/* Four tracers at a time (AVX2 when the build targets it, plain C otherwise): every tracer sums over the beads in
   order with the same operations in both paths (no FMA: the build has -ffp-contract=off), so they give the same
   bits. Idle lanes of the last block repeat its last tracer. */
#define TRACER_LANES 4
static inline void LoadLanes(PetscInt np, PetscInt p0, const PetscReal *X, PetscReal x[], PetscReal y[], PetscReal z[])
{
  const PetscInt nl = np - p0 < TRACER_LANES ? np - p0 : TRACER_LANES;
  for (PetscInt l = 0; l < TRACER_LANES; l++) {
    const PetscInt p = p0 + (l < nl ? l : nl - 1);
    x[l]             = X[3 * p];
    y[l]             = X[3 * p + 1];
    z[l]             = X[3 * p + 2];
  }
}

static inline void StoreLanes(PetscInt np, PetscInt p0, const PetscReal ux[], const PetscReal uy[],
                              const PetscReal uz[], PetscReal *U)
{
  const PetscInt nl = np - p0 < TRACER_LANES ? np - p0 : TRACER_LANES;
  for (PetscInt l = 0; l < nl; l++) {
    U[3 * (p0 + l)]     = ux[l];
    U[3 * (p0 + l) + 1] = uy[l];
    U[3 * (p0 + l) + 2] = uz[l];
  }
}

#if defined(__AVX2__)
  #include <immintrin.h>
static void DisturbanceKernel(PetscInt N, PetscReal a2, const PetscReal *rx, const PetscReal *ry, const PetscReal *rz,
                              const PetscReal *fx, const PetscReal *fy, const PetscReal *fz, PetscInt np,
                              const PetscReal *X, PetscReal *U)
{
  const __m256d va2 = _mm256_set1_pd(a2), one = _mm256_set1_pd(1), three = _mm256_set1_pd(3);
  for (PetscInt p0 = 0; p0 < np; p0 += TRACER_LANES) {
    PetscReal x[4], y[4], z[4], ux[4], uy[4], uz[4];
    __m256d   vx, vy, vz, sx = _mm256_setzero_pd(), sy = _mm256_setzero_pd(), sz = _mm256_setzero_pd();
    LoadLanes(np, p0, X, x, y, z);
    vx = _mm256_loadu_pd(x);
    vy = _mm256_loadu_pd(y);
    vz = _mm256_loadu_pd(z);
    for (PetscInt i = 0; i < N; i++) {
      const __m256d gx = _mm256_set1_pd(fx[i]), gy = _mm256_set1_pd(fy[i]), gz = _mm256_set1_pd(fz[i]);
      const __m256d dx = _mm256_sub_pd(vx, _mm256_set1_pd(rx[i])), dy = _mm256_sub_pd(vy, _mm256_set1_pd(ry[i])),
                    dz = _mm256_sub_pd(vz, _mm256_set1_pd(rz[i]));
      const __m256d d2 =
          _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
      const __m256d R2  = _mm256_max_pd(d2, va2);
      const __m256d iR2 = _mm256_div_pd(one, R2), iR = _mm256_sqrt_pd(iR2), q = _mm256_mul_pd(va2, iR2);
      const __m256d A   = _mm256_mul_pd(iR, _mm256_add_pd(one, _mm256_div_pd(q, three)));
      const __m256d rf =
          _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, gx), _mm256_mul_pd(dy, gy)), _mm256_mul_pd(dz, gz));
      const __m256d C   = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(iR, iR2), _mm256_sub_pd(one, q)), rf);
      sx                = _mm256_add_pd(sx, _mm256_add_pd(_mm256_mul_pd(A, gx), _mm256_mul_pd(C, dx)));
      sy                = _mm256_add_pd(sy, _mm256_add_pd(_mm256_mul_pd(A, gy), _mm256_mul_pd(C, dy)));
      sz                = _mm256_add_pd(sz, _mm256_add_pd(_mm256_mul_pd(A, gz), _mm256_mul_pd(C, dz)));
    }
    _mm256_storeu_pd(ux, sx);
    _mm256_storeu_pd(uy, sy);
    _mm256_storeu_pd(uz, sz);
    StoreLanes(np, p0, ux, uy, uz, U);
  }
}
#else
static void DisturbanceKernel(PetscInt N, PetscReal a2, const PetscReal *rx, const PetscReal *ry, const PetscReal *rz,
                              const PetscReal *fx, const PetscReal *fy, const PetscReal *fz, PetscInt np,
                              const PetscReal *X, PetscReal *U)
{
  for (PetscInt p0 = 0; p0 < np; p0 += TRACER_LANES) {
    PetscReal x[4], y[4], z[4], ux[4] = {0, 0, 0, 0}, uy[4] = {0, 0, 0, 0}, uz[4] = {0, 0, 0, 0};
    LoadLanes(np, p0, X, x, y, z);
    for (PetscInt i = 0; i < N; i++)
      for (PetscInt l = 0; l < TRACER_LANES; l++) {
        const PetscReal dx = x[l] - rx[i], dy = y[l] - ry[i], dz = z[l] - rz[i];
        const PetscReal d2 = dx * dx + dy * dy + dz * dz, R2 = d2 > a2 ? d2 : a2;
        const PetscReal iR2 = 1 / R2, iR = PetscSqrtReal(iR2), q = a2 * iR2;
        const PetscReal A = iR * (1 + q / 3), C = iR * iR2 * (1 - q) * (dx * fx[i] + dy * fy[i] + dz * fz[i]);
        ux[l] += A * fx[i] + C * dx;
        uy[l] += A * fy[i] + C * dy;
        uz[l] += A * fz[i] + C * dz;
      }
    StoreLanes(np, p0, ux, uy, uz, U);
  }
}
#endif

/* U[p] = sum_i G(X_p - R_i) F_i; G = (1/R)[(1 + q/3) I + (1 - q) RR/R^2], q = d^2/(4 R^2), and mu0 I inside a bead
   (R < d/2). Evaluating G at max(R, d/2) gives exactly that: at R = d/2, q = 1 and G = 8/(3d) I = mu0 I, so the
   inner loop has no branch (structure-of-arrays copy of R and F for the kernel). Points are 3-D; a planar filament
   lies at z = 0. */
PetscErrorCode TracerDisturbance(Tracer tr, const PetscReal R[], const PetscReal F[], PetscInt np, const PetscReal X[],
                                 PetscReal U[])
{
  PetscInt         N, dim;
  PetscReal        a2;
  PetscReal       *rx, *ry, *rz, *fx, *fy, *fz;

  PetscFunctionBeginUser;
  if (!tr->Rm) PetscCall(TracerSetUpFilament(tr));
  N   = tr->N;
  dim = tr->dim;
  a2  = 0.25 * tr->d * tr->d;
  rx  = tr->soa;
  ry  = rx + N;
  rz  = ry + N;
  fx  = rz + N;
  fy  = fx + N;
  fz  = fy + N;
  for (PetscInt i = 0; i < N; i++) {
    rx[i] = R[i * dim];
    ry[i] = R[i * dim + 1];
    rz[i] = dim == 3 ? R[i * dim + 2] : 0;
    fx[i] = F[i * dim];
    fy[i] = F[i * dim + 1];
    fz[i] = dim == 3 ? F[i * dim + 2] : 0;
  }
  DisturbanceKernel(N, a2, rx, ry, rz, fx, fy, fz, np, X, U);
  PetscFunctionReturn(0);
}

/* U = G(t) X + sum_i G(X - R_i) F_i with the forces F of the filament state R */
static PetscErrorCode VelocityWithForces(Tracer tr, PetscReal t, const PetscReal R[], const PetscReal F[], PetscInt np,
                                         const PetscReal X[], PetscReal U[])
{
  PetscReal G[9];

  PetscFunctionBeginUser;
  PetscCall(TracerDisturbance(tr, R, F, np, X, U));
  PetscCall(FilamentFlowGradient(tr->fil, t, G));
  for (PetscInt p = 0; p < np; p++)
    for (PetscInt r = 0; r < 3; r++)
      U[3 * p + r] += G[3 * r] * X[3 * p] + G[3 * r + 1] * X[3 * p + 1] + G[3 * r + 2] * X[3 * p + 2];
  PetscFunctionReturn(0);
}

PetscErrorCode TracerVelocity(Tracer tr, PetscReal t, const PetscReal R[], PetscInt np, const PetscReal X[],
                              PetscReal U[])
{
  PetscFunctionBeginUser;
  if (!tr->Rm) PetscCall(TracerSetUpFilament(tr));
  PetscCall(FilamentForces(tr->fil, R, tr->Fm));
  PetscCall(VelocityWithForces(tr, t, R, tr->Fm, np, X, U));
  PetscFunctionReturn(0);
}

/* ---------------------------------------------------------------- positions */

static PetscErrorCode EnsureWork(Tracer tr)
{
  PetscFunctionBeginUser;
  if (tr->wcap >= tr->np) PetscFunctionReturn(0);
  PetscCall(PetscFree5(tr->k1, tr->k2, tr->k3, tr->k4, tr->Xs));
  tr->wcap = tr->np;
  PetscCall(PetscMalloc5(3 * tr->wcap, &tr->k1, 3 * tr->wcap, &tr->k2, 3 * tr->wcap, &tr->k3, 3 * tr->wcap, &tr->k4,
                         3 * tr->wcap, &tr->Xs));
  PetscFunctionReturn(0);
}

PetscErrorCode TracerSetPoints(Tracer tr, PetscInt np, const PetscReal X[])
{
  PetscFunctionBeginUser;
  if (!tr->Rm) PetscCall(TracerSetUpFilament(tr));
  PetscCall(PetscFree2(tr->X, tr->radius));
  tr->np = np;
  PetscCall(PetscMalloc2(3 * np, &tr->X, np, &tr->radius));
  PetscCall(PetscArraycpy(tr->X, X, 3 * np));
  for (PetscInt p = 0; p < np; p++) tr->radius[p] = 0;
  PetscCall(EnsureWork(tr));
  PetscFunctionReturn(0);
}

PetscErrorCode TracerGetPoints(Tracer tr, PetscInt *np, const PetscReal **X)
{
  PetscFunctionBeginUser;
  if (np) *np = tr->np;
  if (X) *X = tr->X;
  PetscFunctionReturn(0);
}

/* circle c has radius rmin + (rmax - rmin) c/(circles - 1), tracer j of it the angle 2 pi j/per_circle (the same angles
   on every circle, so that a set of circles split over several runs, tools/tracers.sh JOBS > 1, is the same set) */
PetscErrorCode TracerPlaceCircles(Tracer tr, const PetscReal R[])
{
  const PetscInt nc = tr->circles, m = tr->per_circle;
  PetscReal      c[3] = {0, 0, 0}, *X;

  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < tr->N; i++)
    for (PetscInt r = 0; r < tr->dim; r++) c[r] += R[i * tr->dim + r] / tr->N;
  if (tr->center_set) {
    c[0] = tr->center[0];
    c[1] = tr->center[1];
  }
  c[2] += tr->z;
  PetscCall(PetscMalloc1(3 * nc * m, &X));
  for (PetscInt k = 0; k < nc; k++) {
    const PetscReal rad = nc > 1 ? tr->rmin + (tr->rmax - tr->rmin) * k / (nc - 1) : tr->rmin;
    for (PetscInt j = 0; j < m; j++) {
      const PetscReal th = 2 * PETSC_PI * j / m;
      X[3 * (k * m + j)]     = c[0] + rad * PetscCosReal(th);
      X[3 * (k * m + j) + 1] = c[1] + rad * PetscSinReal(th);
      X[3 * (k * m + j) + 2] = c[2];
    }
  }
  PetscCall(TracerSetPoints(tr, nc * m, X));
  for (PetscInt k = 0; k < nc; k++)
    for (PetscInt j = 0; j < m; j++)
      tr->radius[k * m + j] = nc > 1 ? tr->rmin + (tr->rmax - tr->rmin) * k / (nc - 1) : tr->rmin;
  PetscCall(PetscFree(X));
  PetscFunctionReturn(0);
}

/* ---------------------------------------------------------------- time stepping */

/* Cubic Hermite interpolant of the filament over a step of length h at theta in [0, 1] */
static void Hermite(PetscInt n, PetscReal th, PetscReal h, const PetscReal R0[], const PetscReal V0[],
                    const PetscReal R1[], const PetscReal V1[], PetscReal Rs[])
{
  const PetscReal t2 = th * th, t3 = t2 * th;
  const PetscReal h00 = 2 * t3 - 3 * t2 + 1, h10 = h * (t3 - 2 * t2 + th), h01 = -2 * t3 + 3 * t2, h11 = h * (t3 - t2);
  for (PetscInt k = 0; k < n; k++) Rs[k] = h00 * R0[k] + h10 * V0[k] + h01 * R1[k] + h11 * V1[k];
}

/* Classical RK4 in the tracers; stages at t0, t0 + h/2 (twice) and t1 see the filament at R0, the Hermite midpoint, R1.
 */
PetscErrorCode TracerAdvance(Tracer tr, PetscReal t0, const PetscReal R0[], const PetscReal V0[], PetscReal t1,
                             const PetscReal R1[], const PetscReal V1[])
{
  const PetscInt  np = tr->np, m = 3 * np;
  const PetscReal h = t1 - t0, tm = t0 + 0.5 * h;

  PetscFunctionBeginUser;
  if (!np) PetscFunctionReturn(0);
  PetscCall(EnsureWork(tr));
  Hermite(tr->n, 0.5, h, R0, V0, R1, V1, tr->Rm);
  PetscCall(FilamentForces(tr->fil, R0, tr->F0));
  PetscCall(FilamentForces(tr->fil, tr->Rm, tr->Fm));
  PetscCall(FilamentForces(tr->fil, R1, tr->F1));
  PetscCall(VelocityWithForces(tr, t0, R0, tr->F0, np, tr->X, tr->k1));
  for (PetscInt k = 0; k < m; k++) tr->Xs[k] = tr->X[k] + 0.5 * h * tr->k1[k];
  PetscCall(VelocityWithForces(tr, tm, tr->Rm, tr->Fm, np, tr->Xs, tr->k2));
  for (PetscInt k = 0; k < m; k++) tr->Xs[k] = tr->X[k] + 0.5 * h * tr->k2[k];
  PetscCall(VelocityWithForces(tr, tm, tr->Rm, tr->Fm, np, tr->Xs, tr->k3));
  for (PetscInt k = 0; k < m; k++) tr->Xs[k] = tr->X[k] + h * tr->k3[k];
  PetscCall(VelocityWithForces(tr, t1, R1, tr->F1, np, tr->Xs, tr->k4));
  for (PetscInt k = 0; k < m; k++) tr->X[k] += h / 6 * (tr->k1[k] + 2 * tr->k2[k] + 2 * tr->k3[k] + tr->k4[k]);
  tr->steps++;
  PetscFunctionReturn(0);
}

/* The velocity row first, then its time: a time in the file has its velocity. Without a stream (tracers driven by
   hand, read with TracerGetPoints) the samples are counted only. */
static PetscErrorCode ProbeSample(Tracer tr, PetscReal t, const PetscReal R[])
{
  PetscReal u[3];

  PetscFunctionBeginUser;
  tr->prows++;
  if (!tr->st) PetscFunctionReturn(0);
  PetscCall(TracerVelocity(tr, t, R, 1, tr->probe, u));
  PetscCall(IOStreamAppend(tr->st, tr->id_pv, u));
  PetscCall(IOStreamAppend(tr->st, tr->id_pt, &t));
  PetscFunctionReturn(0);
}

PetscErrorCode TracerAttach(Tracer tr, Integrator in)
{
  PetscFunctionBeginUser;
  if (!tr->Rm) PetscCall(TracerSetUpFilament(tr));
  PetscCall(IntegratorSetStepMonitor(in, TracerStepMonitor, tr));
  PetscFunctionReturn(0);
}

/* The probe's first sample is the start itself; later ones lie on the global grid j T/probe_rate. */
PetscErrorCode TracerBegin(Tracer tr, PetscReal t, const PetscReal R[])
{
  PetscFunctionBeginUser;
  if (!tr->Rm) PetscCall(TracerSetUpFilament(tr));
  tr->prows = 0;
  PetscCall(ProbeSample(tr, t, R));
  tr->pnext = (PetscInt)PetscFloorReal(t * tr->probe_rate / tr->T + 1e-9) + 1;
  PetscFunctionReturn(0);
}

PetscErrorCode TracerRelease(Tracer tr, PetscReal t, const PetscReal R[])
{
  PetscFunctionBeginUser;
  if (tr->circles) PetscCall(TracerPlaceCircles(tr, R));
  tr->released  = PETSC_TRUE;
  tr->t_release = t;
  tr->rows      = 0;
  PetscFunctionReturn(0);
}

/* The positions row first, then its time: a time in the file has its positions (TracerLoad finds a restart's row by
   its time). The initial radii go out with the first row. */
PetscErrorCode TracerRecord(Tracer tr, PetscReal t)
{
  PetscFunctionBeginUser;
  if (!tr->np) PetscFunctionReturn(0);
  PetscCheck(tr->st && tr->id_x >= 0 && tr->np == tr->circles * tr->per_circle, PETSC_COMM_SELF, PETSC_ERR_ORDER,
             "TracerRecord() needs TracerSetStream() and the -tracers_circles x -tracers_per_circle tracers");
  if (!tr->radius_written) {
    for (PetscInt p = 0; p < tr->np; p++) PetscCall(IOStreamAppend(tr->st, tr->id_r, &tr->radius[p]));
    tr->radius_written = PETSC_TRUE;
  }
  PetscCall(IOStreamAppend(tr->st, tr->id_x, tr->X));
  PetscCall(IOStreamAppend(tr->st, tr->id_t, &t));
  tr->rows++;
  PetscFunctionReturn(0);
}

/* After every accepted filament step [t0, t1]: the end velocities (the start one reused from the previous step when
   the state is the same bits), one RK4 step of the released tracers, and the probe samples that fall in (t0, t1]. */
PetscErrorCode TracerStepMonitor(void *ctx, PetscReal t0, const PetscReal R0[], PetscReal t1, const PetscReal R1[])
{
  Tracer          tr   = (Tracer)ctx;
  const PetscReal dtp  = tr->T / tr->probe_rate, eps = 1e-9 * dtp, h = t1 - t0;
  const PetscBool move = tr->released && tr->np > 0 ? PETSC_TRUE : PETSC_FALSE;
  PetscBool       probe, same = PETSC_FALSE;
  PetscLogDouble  ta, tb;

  PetscFunctionBeginUser;
  probe = tr->prows > 0 && tr->pnext * dtp <= t1 + eps ? PETSC_TRUE : PETSC_FALSE;
  if (!move && !probe) PetscFunctionReturn(0);
  PetscCall(PetscTime(&ta));
  PetscCall(PetscLogEventBegin(tr->ev_step, 0, 0, 0, 0));
  if (tr->cache && tr->tc == t0) PetscCall(PetscArraycmp(tr->Rc, R0, tr->n, &same));
  if (same) PetscCall(PetscArraycpy(tr->V0, tr->V1, tr->n));
  else PetscCall(FilamentVelocity(tr->fil, t0, R0, tr->V0));
  PetscCall(FilamentVelocity(tr->fil, t1, R1, tr->V1));
  PetscCall(PetscArraycpy(tr->Rc, R1, tr->n));
  tr->tc    = t1;
  tr->cache = PETSC_TRUE;
  if (move) PetscCall(TracerAdvance(tr, t0, R0, tr->V0, t1, R1, tr->V1));
  while (tr->prows > 0 && tr->pnext * dtp <= t1 + eps) {
    const PetscReal tp = tr->pnext * dtp;
    PetscReal       th = h > 0 ? (tp - t0) / h : 1;
    th                 = PetscMin(1, PetscMax(0, th));
    Hermite(tr->n, th, h, R0, tr->V0, R1, tr->V1, tr->Rm);
    PetscCall(ProbeSample(tr, tp, tr->Rm));
    tr->pnext++;
  }
  PetscCall(PetscLogEventEnd(tr->ev_step, 0, 0, 0, 0));
  PetscCall(PetscTime(&tb));
  tr->seconds += tb - ta;
  PetscFunctionReturn(0);
}

PetscErrorCode TracerGetCost(Tracer tr, PetscInt *steps, PetscLogDouble *seconds)
{
  PetscFunctionBeginUser;
  if (steps) *steps = tr->steps;
  if (seconds) *seconds = tr->seconds;
  PetscFunctionReturn(0);
}

/* /tracers in the stream: probe_time (m x 1), probe_velocity (m x 3), and with -tracers_circles also time (rows x 1),
   positions (rows x np x 3) and initial_radius (np x 1), empty until the release; the options and the scheme as
   attributes (TracerUpdateStream adds those that change during the run). */
PetscErrorCode TracerSetStream(Tracer tr, IOStream st)
{
  const char    *g  = "/tracers";
  const PetscInt np = tr->circles * tr->per_circle;

  PetscFunctionBeginUser;
  tr->st   = st;
  tr->id_t = tr->id_x = tr->id_r = -1;
  if (!tr->active) PetscFunctionReturn(0);
  PetscCall(IOStreamAddTable(st, g, "probe_time", 1, 1, &tr->id_pt));
  PetscCall(IOStreamAddTable(st, g, "probe_velocity", 3, 1, &tr->id_pv));
  if (np) {
    PetscCall(IOStreamAddTable(st, g, "time", 1, 1, &tr->id_t));
    PetscCall(IOStreamAddTable(st, g, "positions", np, 3, &tr->id_x));
    PetscCall(IOStreamAddTable(st, g, "initial_radius", 1, 1, &tr->id_r));
  }
  PetscCall(IOStreamWriteAttributeInt(st, g, "count", np));
  PetscCall(IOStreamWriteAttributeInt(st, g, "circles", tr->circles));
  PetscCall(IOStreamWriteAttributeInt(st, g, "per_circle", tr->per_circle));
  PetscCall(IOStreamWriteAttributeReal(st, g, "radius_min", tr->rmin));
  PetscCall(IOStreamWriteAttributeReal(st, g, "radius_max", tr->rmax));
  PetscCall(IOStreamWriteAttributeReal(st, g, "z", tr->z));
  PetscCall(IOStreamWriteAttributeInt(st, g, "start_period", tr->start_period));
  PetscCall(IOStreamWriteAttributeReal(st, g, "probe_x", tr->probe[0]));
  PetscCall(IOStreamWriteAttributeReal(st, g, "probe_y", tr->probe[1]));
  PetscCall(IOStreamWriteAttributeReal(st, g, "probe_z", tr->probe[2]));
  PetscCall(IOStreamWriteAttributeInt(st, g, "probe_rate", tr->probe_rate));
  PetscCall(IOStreamWriteAttributeString(
      st, g, "scheme",
      "RK4 per accepted filament step, filament at the stages from the cubic Hermite interpolant of the step"));
  PetscCall(IOStreamWriteAttributeString(st, g, "kernel",
                                         "U0 + sum_i G(r - R_i) F_i, G = (1/R)[I + RR/R^2 + d^2/(4R^2)(I/3 - RR/R^2)] "
                                         "(8 pi eta = 1); mu0 I inside a bead (R < d/2)"));
  PetscCall(TracerUpdateStream(tr));
  PetscFunctionReturn(0);
}

PetscErrorCode TracerUpdateStream(Tracer tr)
{
  const char *g = "/tracers";

  PetscFunctionBeginUser;
  if (!tr->active || !tr->st) PetscFunctionReturn(0);
  PetscCall(IOStreamWriteAttributeInt(tr->st, g, "released", tr->released && tr->rows ? 1 : 0));
  PetscCall(IOStreamWriteAttributeReal(tr->st, g, "release_time", tr->released ? tr->t_release : -1));
  PetscCall(IOStreamWriteAttributeInt(tr->st, g, "steps", tr->steps));
  PetscCall(IOStreamWriteAttributeReal(tr->st, g, "wall_time", (PetscReal)tr->seconds));
  PetscFunctionReturn(0);
}

/* The tracers of a file written through TracerSetStream(), at the row whose time equals t bitwise (a restart at one of
   the file's snapshots after the release); *restored false if the file has no such row. The count must match. */
PetscErrorCode TracerLoad(Tracer tr, const char *path, PetscReal t, PetscBool *restored)
{
  PetscViewer v;
  PetscBool   has;
  PetscInt    rows, cols, one, k = -1;
  PetscReal  *pos, *tt, *rad;

  PetscFunctionBeginUser;
  *restored = PETSC_FALSE;
  if (!tr->active || !tr->circles) PetscFunctionReturn(0);
  PetscCall(PetscViewerHDF5Open(PETSC_COMM_SELF, path, FILE_MODE_READ, &v));
  PetscCall(PetscViewerHDF5HasDataset(v, "/tracers/positions", &has));
  PetscCall(PetscViewerDestroy(&v));
  if (!has) PetscFunctionReturn(0);
  PetscCall(IOReadTable(path, "/tracers", "time", &rows, &one, &tt));
  for (PetscInt r = 0; r < rows; r++)
    if (tt[r] == t) k = r;
  PetscCall(PetscFree(tt));
  if (k < 0) PetscFunctionReturn(0);
  PetscCall(IOReadTableRow(path, "/tracers", "positions", k, &rows, &cols, &pos)); /* that row only */
  /* pos and rad are freed before the errors below, user errors that end the program (-malloc_dump lists nothing) */
  if (cols != 3 * tr->circles * tr->per_circle) PetscCall(PetscFree(pos));
  PetscCheck(cols == 3 * tr->circles * tr->per_circle, PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
             "%s has %" PetscInt_FMT " tracers but this run has -tracers_circles %" PetscInt_FMT
             " x -tracers_per_circle %" PetscInt_FMT ": pass the file's tracer options",
             path, cols / 3, tr->circles, tr->per_circle);
  for (PetscInt i = 0; i < cols; i++)
    if (PetscIsInfOrNanReal(pos[i])) {
      PetscCall(PetscFree(pos));
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
              "%s: row %" PetscInt_FMT " of /tracers/positions contains NaN or Inf", path, k);
    }
  PetscCall(TracerSetPoints(tr, cols / 3, pos));
  PetscCall(PetscFree(pos));
  PetscCall(IOReadTable(path, "/tracers", "initial_radius", &rows, &one, &rad));
  if (rows * one != tr->np) PetscCall(PetscFree(rad));
  PetscCheck(rows * one == tr->np, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "%s: /tracers/initial_radius has %" PetscInt_FMT " values, expected %" PetscInt_FMT, path, rows * one,
             tr->np);
  PetscCall(PetscArraycpy(tr->radius, rad, tr->np));
  PetscCall(PetscFree(rad));
  PetscCall(IOReadAttributeReal(path, "/tracers", "release_time", &tr->t_release));
  tr->released = PETSC_TRUE;
  tr->rows     = 0;
  *restored    = PETSC_TRUE;
  PetscFunctionReturn(0);
}

/* Integrator: PETSc TS on the autonomous system (R, tau)' = (V(tau, R), 1) with the exact dense Jacobian.
   Two TS share the -integ_ options: "ts" adapts its steps and records them, "frozen" replays the recorded
   sequence with TSADAPTNONE, so that for a Rosenbrock method the map R0 -> R1 is a smooth function of R0.
   Also registers the paper's Cash-Karp 5(4) tableau as TSRK type "ck5", RODASP as TSROSW type "rodasp" and
   the TS type "rodas5p" (src/rodas5p.c). */
#include <integrator.h>
#include <petscblaslapack.h>
#include <private/filamentimpl.h>
#include <private/integratorimpl.h>
#include <private/options.h>

struct _p_Integrator {
  Filament        fil;
  TS              ts, frozen;
  Vec             X;
  Mat             J, Jf;
  PetscInt        n;                /* filament state size; the TS state has n + 1 entries (n + 2 in a turning frame) */
  IntegratorFrame frame_req;        /* -integ_frame as asked for (IntegratorSetFrame() sets its default): may be auto */
  IntegratorFrame frame;            /* as resolved by IntegratorSetUp(): lab or corotating */
  PetscInt        nx;               /* TS state size */
  PetscReal      *wv, *wr;          /* work (turning frame): the velocity in frame axes, dOmega/dR; n each */
  IntegratorCommon cfg;             /* -integ_dt0, -integ_max_strain, -integ_jacobian_type, the device step */
  PetscBool       options_read;     /* IntegratorSetFromOptions() has run */
  PetscReal      *tsteps;           /* recorded accepted step sizes */
  PetscReal       tpre, hpre;       /* time and step size at the start of the step being taken */
  PetscInt        nsteps, maxsteps; /* recorded count, capacity */
  PetscReal       t0, t1;           /* interval of the recording */
  PetscBool       setup, monitor;
  PetscInt        monitor_stride;   /* -integ_monitor prints every this many accepted steps */
  PetscBool        monitor_summary; /* one line per integration: steps, step-size range, strain and distance extremes */
  PetscBool       is_explicit;      /* the adaptive TS is an explicit type (only for the diagnosis) */
  PetscBool       strain_stop;      /* the last integration was stopped by -integ_max_strain */
  PetscReal       stop_strain, stop_t;
  struct {
    PetscReal dtmin, dtmax, strain, dmin, eb0, es0;
  } run; /* extremes over the accepted steps of the current integration (-integ_monitor_summary) */
  IntegratorStepMonitor step_monitor; /* called after every accepted adaptive step (tracers, observers) */
  void                 *step_ctx;
  PetscReal            *Rpre;         /* state at the start of the step being taken (only with a step monitor) */
  IntegratorStats stats;
  PetscInt rej_seen[2], lits_seen[2]; /* TS counters already added to stats (the frozen TS's run over its lifetime) */
  PetscLogEvent           ev_rhs, ev_jac, ev_fac, ev_sol;
  PetscBool              jac_cuda; /* resolved: the implicit step's matrix lives on the device */
  PetscReal             *lu;       /* the adaptive TS's step factors on the CPU (HostLU), nx^2, and pivots */
  PetscBLASInt          *lupiv;
  PetscBool              host_lu;  /* the adaptive TS is Rodas5P with HostLU: its steps can be captured */
  IntegratorLinearization capture; /* filled by the next IntegratorIntegrate() (IntegratorCaptureLinearization) */
  size_t                 capture_bytes;
  PetscLogEvent          ev_hfac, ev_hsol;
  PetscBool              resident; /* -integ_step_resident: the device step runs a step's stages on the device */
  PetscBool              graph;    /* -integ_step_graph: those stages as one CUDA graph a step */
  PetscBool              tangent_device; /* -integ_tangent_device: blocks of the map's tangent where the step's are */
  PetscLogEvent          ev_stages;
  PetscInt               rk_s;     /* Rodas5P's stages and coefficients, for the resident stages */
  PetscReal              rk_a[INTEGRATOR_RODAS5P_STAGES * INTEGRATOR_RODAS5P_STAGES];
  PetscReal              rk_C[INTEGRATOR_RODAS5P_STAGES * INTEGRATOR_RODAS5P_STAGES], rk_m[INTEGRATOR_RODAS5P_STAGES];
};

const char *const IntegratorJacobianTypes[] = {"auto", "cpu", "cuda", "IntegratorJacobianType", "INTEGRATOR_JACOBIAN_",
                                               NULL};
const char *const IntegratorFrames[] = {"lab", "corotating", "auto", "IntegratorFrame", "INTEGRATOR_FRAME_", NULL};

static PetscBool IntegratorRegistered = PETSC_FALSE;

/* Cash & Karp (1990) embedded 5(4) pair, the integrator of the paper and its public code, as TSRK "ck5";
   and RODASP (Steinebach 1995), a 6-stage stiffly accurate L-stable Rosenbrock method of order 4 (also for
   parabolic problems: no order reduction on stiff modes) with an embedded order-3 solution, as TSROSW "rodasp".
   PETSc 3.18 ships neither. RODASP in the untransformed (alpha, gamma) form TSRosWRegister() takes. */
static PetscErrorCode RegisterRODASP(void)
{
  const PetscReal g = 0.25;
  const PetscReal al[6][6] = {
    {0,                    0,                     0,                   0,                   0,    0},
    {0.75,                 0,                     0,                   0,                   0,    0},
    {8.6120400814152190E-2, 0.1238795991858478,   0,                   0,                   0,    0},
    {0.7749345355073236,   0.1492651549508680,    -0.2941996904581916, 0,                   0,    0},
    {5.308746682646142,    1.330892140037269,     -5.374137811655562,  -0.2655010110278497, 0,    0},
    {-1.764437648774483,   -0.4747565572063027,   2.369691846915802,   0.6195023590649829,  0.25, 0}
  };
  const PetscReal be[6][6] = { /* alpha + gamma (off-diagonal) */
    {0,                     0,                      0,                  0,                  0,                   0},
    {0.0,                   0,                      0,                  0,                  0,                   0},
    {-0.049392,             -0.014112,              0,                  0,                  0,                   0},
    {-0.4820494693877561,   -0.1008795555555556,    0.9267290249433117, 0,                  0,                   0},
    {-1.764437648774483,    -0.4747565572063027,    2.369691846915802,  0.6195023590649829, 0,                   0},
    {-8.0368370789113464E-2, -5.6490613592447572E-2, 0.4882856300427991, 0.5057162114816189, -0.1071428571428569, 0}
  };
  PetscReal A[36], G[36], b[6], bembed[6];

  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < 6; i++)
    for (PetscInt j = 0; j < 6; j++) {
      A[i * 6 + j] = al[i][j];
      G[i * 6 + j] = i == j ? g : (j < i ? be[i][j] - al[i][j] : 0);
    }
  for (PetscInt j = 0; j < 5; j++) {
    b[j]      = be[5][j];
    bembed[j] = be[4][j];
  }
  b[5]      = g;
  bembed[4] = g;
  bembed[5] = 0;
  PetscCall(TSRosWRegister("rodasp", 4, 6, A, G, b, bembed, 0, NULL));
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorRegisterAll(void)
{
  const PetscReal A[36] = {0,
                           0,
                           0,
                           0,
                           0,
                           0,
                           1.0 / 5,
                           0,
                           0,
                           0,
                           0,
                           0,
                           3.0 / 40,
                           9.0 / 40,
                           0,
                           0,
                           0,
                           0,
                           3.0 / 10,
                           -9.0 / 10,
                           6.0 / 5,
                           0,
                           0,
                           0,
                           -11.0 / 54,
                           5.0 / 2,
                           -70.0 / 27,
                           35.0 / 27,
                           0,
                           0,
                           1631.0 / 55296,
                           175.0 / 512,
                           575.0 / 13824,
                           44275.0 / 110592,
                           253.0 / 4096,
                           0};
  const PetscReal b[6]  = {37.0 / 378, 0, 250.0 / 621, 125.0 / 594, 0, 512.0 / 1771};
  const PetscReal c[6]  = {0, 1.0 / 5, 3.0 / 10, 3.0 / 5, 1, 7.0 / 8};
  const PetscReal be[6] = {2825.0 / 27648, 0, 18575.0 / 48384, 13525.0 / 55296, 277.0 / 14336, 1.0 / 4};

  PetscFunctionBeginUser;
  if (IntegratorRegistered) PetscFunctionReturn(0);
  PetscCall(TSRKRegister("ck5", 5, 6, A, b, c, be, 0, NULL));
  PetscCall(RegisterRODASP());
  PetscCall(IntegratorRegisterRodas5P());
  IntegratorRegistered = PETSC_TRUE;
  PetscFunctionReturn(0);
}

static PetscErrorCode FrameVelocity(Integrator, const PetscReal x[], PetscReal y[]);
static PetscErrorCode ToLab(Integrator, const PetscReal x[], PetscReal R[]);

static PetscErrorCode RHSFunction(TS ts, PetscReal t, Vec X, Vec Y, void *ctx)
{
  Integrator         in = (Integrator)ctx;
  const PetscScalar *x;
  PetscScalar       *y;

  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(in->ev_rhs, 0, 0, 0, 0));
  PetscCall(VecGetArrayRead(X, &x));
  PetscCall(VecGetArrayWrite(Y, &y));
  PetscCall(IntegratorStateFunction(in, x, y));
  PetscCall(VecRestoreArrayWrite(Y, &y));
  PetscCall(VecRestoreArrayRead(X, &x));
  in->stats.rhs++;
  PetscCall(PetscLogEventEnd(in->ev_rhs, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

/* The co-rotating frame (-integ_frame corotating, planar). The state is (r, tau, theta): lab positions R = Q(theta) r,
   Q the rotation by theta, and
       r' = v - Omega E r,   theta' = Omega,   v = Q^T V(Q r),   Omega = sum_i (r_i - rbar) x v_i / sum_i |r_i -
   rbar|^2, E the rotation by 90 degrees: v is the lab velocity in the turning axes (the elastic and hydrodynamic parts
   do not depend on the axes; the flow's gradient becomes Q^T G Q), Omega the filament's least-squares angular velocity.
   Why: the exact flow keeps a straight filament straight, but in lab axes a Runge-Kutta or Rosenbrock step does not
   (it sums stage velocities taken along lines of different directions with tension velocities that are not affine in
   arc length), so the straight orbit is only an orbit to the local truncation error, which the compressional part of
   the period amplifies (bench/straight_noise.sh: max |kappa| ~1e-4 after one period at N = 32, rtol 1e-9). In these
   axes a straight filament's velocity is along its line plus a translation, every stage of a step is a line parallel
   to the first, and it stays straight to rounding. Same solution, other discretization error. */
static PetscErrorCode FrameVelocity(Integrator in, const PetscReal x[], PetscReal y[])
{
  const PetscInt N = in->fil->N, n = in->n;
  PetscReal      cx = 0, cy = 0, S = 0, mom = 0, Om;

  PetscFunctionBeginUser;
  PetscCall(FilamentVelocityInFrame(in->fil, x[n], x[n + 1], x, y));
  for (PetscInt i = 0; i < N; i++) cx += x[2 * i], cy += x[2 * i + 1];
  cx /= N, cy /= N;
  for (PetscInt i = 0; i < N; i++) {
    const PetscReal dx = x[2 * i] - cx, dy = x[2 * i + 1] - cy;
    S += dx * y[2 * i + 1] - dy * y[2 * i];
    mom += dx * dx + dy * dy;
  }
  Om = S / mom;
  for (PetscInt i = 0; i < N; i++) { /* - Omega E r, E r_i = (-y_i, x_i) */
    y[2 * i] += Om * x[2 * i + 1];
    y[2 * i + 1] -= Om * x[2 * i];
  }
  y[n]     = 1;
  y[n + 1] = Om;
  PetscFunctionReturn(0);
}

/* a I + b J of the co-rotating system at x = (r, tau, theta) into the column-major p (order and leading dimension
   n + 2). With Jv = dv/dr (the lab Jacobian in the turning axes), u_i = E (r_i - rbar), V = sum_i v_i:
     dOmega/dr_k = ((v_k - V/N)^T E + (u^T Jv)_k - 2 Omega (r_k - rbar)^T) / mom,
     dOmega/dz = u^T (dv/dz) / mom for z = tau, theta (dv/dtau = Q^T (dG/dt) Q r, dv/dtheta = (Ghat E - E Ghat) r),
   and d(r')/d(r, tau, theta) = (Jv, dv/dtau, dv/dtheta) - (E r) dOmega/d(r, tau, theta) - Omega (I_N (x) E, 0, 0). */
static PetscErrorCode FrameStepMatrix(Integrator in, const PetscReal x[], PetscReal a, PetscReal b, PetscReal p[])
{
  const PetscInt N = in->fil->N, n = in->n, ld = n + 2;
  PetscReal *v = in->wv, *w = in->wr, G[9], Gt[9], Gth[9], cx = 0, cy = 0, S = 0, mom = 0, Om, Vx = 0, Vy = 0, wt = 0,
            wth = 0;

  PetscFunctionBeginUser;
  PetscCall(FilamentVelocityJacobianInFrame(in->fil, x[n], x[n + 1], x, ld, p));
  PetscCall(FilamentVelocityInFrame(in->fil, x[n], x[n + 1], x, v));
  PetscCall(FilamentFlowGradientInFrame(in->fil, x[n], x[n + 1], G, Gt, Gth));
  for (PetscInt i = 0; i < N; i++) cx += x[2 * i], cy += x[2 * i + 1], Vx += v[2 * i], Vy += v[2 * i + 1];
  cx /= N, cy /= N, Vx /= N, Vy /= N;
  for (PetscInt i = 0; i < N; i++) {
    const PetscReal dx = x[2 * i] - cx, dy = x[2 * i + 1] - cy;
    S += dx * v[2 * i + 1] - dy * v[2 * i];
    mom += dx * dx + dy * dy;
  }
  Om = S / mom;
  /* the tau and theta columns of dv, and their u-weighted sums */
  for (PetscInt i = 0; i < N; i++) {
    const PetscReal rx = x[2 * i], ry = x[2 * i + 1], ux = -(ry - cy), uy = rx - cx;
    const PetscReal tx = Gt[0] * rx + Gt[1] * ry, ty = Gt[3] * rx + Gt[4] * ry;
    const PetscReal hx = Gth[0] * rx + Gth[1] * ry, hy = Gth[3] * rx + Gth[4] * ry;
    p[n * ld + 2 * i] = tx, p[n * ld + 2 * i + 1] = ty;
    p[(n + 1) * ld + 2 * i] = hx, p[(n + 1) * ld + 2 * i + 1] = hy;
    wt += ux * tx + uy * ty;
    wth += ux * hx + uy * hy;
  }
  wt /= mom, wth /= mom;
  /* one pass over the columns q (each stays in cache): dOmega/dq from the column of Jv, then the column's r' rows
     less (E r) dOmega/dq, its Omega row, and the scaling by b and shift by a */
  for (PetscInt q = 0; q < n + 2; q++) {
    PetscReal *col = &p[q * ld], dq;
    if (q < n) {
      const PetscInt k = q / 2, c = q % 2;
      PetscReal      sum = c == 0 ? v[2 * k + 1] - Vy : -(v[2 * k] - Vx);
      for (PetscInt i = 0; i < N; i++) sum += -(x[2 * i + 1] - cy) * col[2 * i] + (x[2 * i] - cx) * col[2 * i + 1];
      sum -= 2 * Om * (x[q] - (c ? cy : cx));
      dq = sum / mom;
    } else dq = q == n ? wt : wth;
    for (PetscInt i = 0; i < N; i++) {
      col[2 * i]     = b * (col[2 * i] + x[2 * i + 1] * dq);
      col[2 * i + 1] = b * (col[2 * i + 1] - x[2 * i] * dq);
    }
    if (q < n) { /* - Omega I (x) E: +Omega at (2k, 2k + 1), -Omega at (2k + 1, 2k) */
      if (q % 2) col[q - 1] += b * Om;
      else col[q + 1] -= b * Om;
    }
    col[n]     = 0;
    col[n + 1] = b * dq;
    col[q] += a;
  }
  PetscFunctionReturn(0);
}

/* a I + b J of the autonomous system (J = d(V, 1)/d(R, tau), order n + 1) at x = (R, tau) into the column-major P with
   leading dimension n + 1; shared with the Ensemble's block-diagonal step (src/ensemble.c). */
PetscErrorCode IntegratorStepMatrix(Filament fil, const PetscReal x[], PetscReal a, PetscReal b, PetscReal p[])
{
  const PetscInt N = fil->N, dim = fil->dim, n = N * dim, lda = n + 1;
  PetscReal      dG[9];

  PetscFunctionBeginUser;
  PetscCall(FilamentFlowGradientRate(fil, x[n], dG));
  PetscCall(FilamentVelocityJacobian(fil, x[n], x, lda, p));
  if (b != 1)
    for (PetscInt k = 0; k < n; k++)
      for (PetscInt i = 0; i < n; i++) p[k * lda + i] *= b;
  for (PetscInt i = 0; i < N; i++) /* dV/dtau = (dG/dt) R */
    for (PetscInt r = 0; r < dim; r++) {
      PetscReal s = 0;
      for (PetscInt c = 0; c < dim; c++) s += dG[r * 3 + c] * x[i * dim + c];
      p[n * lda + i * dim + r] = b * s;
    }
  for (PetscInt k = 0; k <= n; k++) p[k * lda + n] = 0;
  for (PetscInt k = 0; k <= n; k++) p[k * lda + k] += a;
  PetscFunctionReturn(0);
}

/* Dense J = dV/dR of the autonomous system into the column-major P: a P + b J. */
static PetscErrorCode FillJacobian(Integrator in, Vec X, PetscReal a, PetscReal b, Mat P)
{
  const PetscScalar *x;
  PetscScalar       *p;

  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(in->ev_jac, 0, 0, 0, 0));
  PetscCall(VecGetArrayRead(X, &x));
  PetscCall(MatDenseGetArrayWrite(P, &p)); /* column-major, leading dimension n + 1 (n + 2) */
  if (in->frame == INTEGRATOR_FRAME_COROTATING) PetscCall(FrameStepMatrix(in, x, a, b, p));
  else PetscCall(IntegratorStepMatrix(in->fil, x, a, b, p));
  PetscCall(MatDenseRestoreArrayWrite(P, &p));
  PetscCall(VecRestoreArrayRead(X, &x));
  PetscCall(MatAssemblyBegin(P, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(P, MAT_FINAL_ASSEMBLY));
  in->stats.jac++;
  PetscCall(PetscLogEventEnd(in->ev_jac, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

static PetscErrorCode RHSJacobian(TS ts, PetscReal t, Vec X, Mat A, Mat P, void *ctx)
{
  PetscFunctionBeginUser;
  PetscCall(FillJacobian((Integrator)ctx, X, 0, 1, P));
  PetscFunctionReturn(0);
}

/* Implicit form Xdot - V(X) = 0: TSROSW and TSARKIMEX treat an RHS function explicitly, so the stiff filament
   must be given to them (and to every implicit type, for uniformity) as an IFunction. */
static PetscErrorCode IFunction(TS ts, PetscReal t, Vec X, Vec Xdot, Vec F, void *ctx)
{
  PetscFunctionBeginUser;
  PetscCall(RHSFunction(ts, t, X, F, ctx));
  PetscCall(VecAYPX(F, -1.0, Xdot));
  PetscFunctionReturn(0);
}

/* With the device step (-integ_jacobian_type cuda) P = shift I - J is assembled on the GPU and stays there: the host
   Mat is only assembled again, so that its state says it changed and the KSP sets up its PC (DeviceStepSetUp: the
   factorization) before the next solve. (The TS steps seen so far refactor anyway; this does not rely on it.) */
static PetscErrorCode IJacobian(TS ts, PetscReal t, Vec X, Vec Xdot, PetscReal shift, Mat A, Mat P, void *ctx)
{
  Integrator in = (Integrator)ctx;

  PetscFunctionBeginUser;
  if (in->jac_cuda) {
    const PetscScalar *x;
    PetscCall(PetscLogEventBegin(in->ev_jac, 0, 0, 0, 0));
    PetscCall(VecGetArrayRead(X, &x));
    PetscCall(FilamentCUDAStepAssemble(in->fil, x[in->n], x, shift));
    PetscCall(VecRestoreArrayRead(X, &x));
    PetscCall(MatAssemblyBegin(P, MAT_FINAL_ASSEMBLY)); /* a new state: the KSP refactors */
    PetscCall(MatAssemblyEnd(P, MAT_FINAL_ASSEMBLY));
    in->stats.jac++;
    PetscCall(PetscLogEventEnd(in->ev_jac, 0, 0, 0, 0));
  } else PetscCall(FillJacobian(in, X, shift, -1, P));
  PetscFunctionReturn(0);
}

/* The PC of the device step (FilamentCUDAStepFactor, FilamentCUDAStepSolve): cuSOLVER's LU or the inverse solver on
   the device (cuda/ofcuda.h). Written as a PCSHELL because PETSc 3.18 here has no CUDA: its own dense LU would need P
   on the host. A singular P is reported as a PC failure, which the Rosenbrock step treats like PETSc's LU (a failed
   linear solve: the step is retried shorter). */
static PetscErrorCode DeviceStepSetUp(PC pc)
{
  Integrator in;
  PetscBool  singular;

  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &in));
  PetscCall(PetscLogEventBegin(in->ev_fac, 0, 0, 0, 0));
  PetscCall(FilamentCUDAStepFactor(in->fil, &singular));
  PetscCall(PetscLogEventEnd(in->ev_fac, 0, 0, 0, 0));
  if (singular) PetscCall(PCSetFailedReason(pc, PC_FACTOR_NUMERIC_ZEROPIVOT));
  PetscFunctionReturn(0);
}

static PetscErrorCode DeviceStepApply(PC pc, Vec b, Vec x)
{
  Integrator         in;
  const PetscScalar *pb;
  PetscScalar       *px;

  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &in));
  PetscCall(PetscLogEventBegin(in->ev_sol, 0, 0, 0, 0));
  PetscCall(VecGetArrayRead(b, &pb));
  PetscCall(VecGetArrayWrite(x, &px));
  PetscCall(FilamentCUDAStepSolve(in->fil, pb, px));
  PetscCall(VecRestoreArrayWrite(x, &px));
  PetscCall(VecRestoreArrayRead(b, &pb));
  PetscCall(PetscLogEventEnd(in->ev_sol, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

/* The stages of a Rodas5P step on the device (-integ_step_resident, TSRodas5PSetStages_C): the inverse solver's
   factor, then every stage's argument, velocity, right-hand side and solve where P and its inverse are, with X0 sent
   and X1 and u_8 fetched once a step (FilamentCUDAStepStages); the TS keeps the step control. A step whose solves
   miss their backward-error bound, or whose P the LU serves, goes back to the TS's own loop, which solves stage by
   stage through the PC below (the factor is not repeated). */
static PetscErrorCode DeviceStages(TS ts, PetscReal h, Vec X0, Vec X, Vec ulast, PetscBool *done, PetscBool *failed,
                                   void *ctx)
{
  Integrator         in = (Integrator)ctx;
  PetscBool          singular;
  const PetscScalar *x0;
  PetscScalar       *x, *u;

  PetscFunctionBeginUser;
  (void)ts;
  *done = *failed = PETSC_FALSE;
  if (!in->resident || in->fil->step_solver != FILAMENT_STEP_SOLVER_INVERSE) PetscFunctionReturn(0);
  PetscCall(PetscLogEventBegin(in->ev_fac, 0, 0, 0, 0));
  PetscCall(FilamentCUDAStepFactor(in->fil, &singular));
  PetscCall(PetscLogEventEnd(in->ev_fac, 0, 0, 0, 0));
  if (singular) {
    *failed = PETSC_TRUE;
    PetscFunctionReturn(0);
  }
  PetscCall(PetscLogEventBegin(in->ev_stages, 0, 0, 0, 0));
  PetscCall(VecGetArrayRead(X0, &x0));
  PetscCall(VecGetArray(X, &x));
  PetscCall(VecGetArray(ulast, &u));
  PetscCall(FilamentCUDAStepStages(in->fil, in->rk_s, in->rk_a, in->rk_C, in->rk_m, h, x0, x, u, in->graph, done));
  PetscCall(VecRestoreArray(ulast, &u));
  PetscCall(VecRestoreArray(X, &x));
  PetscCall(VecRestoreArrayRead(X0, &x0));
  if (*done) in->stats.rhs += in->rk_s;
  PetscCall(PetscLogEventEnd(in->ev_stages, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

/* The PC of the adaptive TS's CPU step with Rodas5P: LAPACK getrf on a copy of P and getrs per solve, the operations
   of PETSc's dense LU (MatLUFactor_SeqDense), so the map is unchanged, but with the factors and pivots where the
   integrator can hand them to the map's tangent (IntegratorCaptureLinearization): PETSc 3.18 keeps a dense factor's
   pivots private. A zero pivot is a PC failure, which the step treats as PETSc's LU's (retried shorter). */
static PetscErrorCode HostLUSetUp(PC pc)
{
  Integrator         in;
  Mat                P;
  const PetscScalar *p;
  PetscInt           lda;
  PetscBLASInt       bn, info;

  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &in));
  PetscCall(PCGetOperators(pc, NULL, &P));
  PetscCall(PetscLogEventBegin(in->ev_hfac, 0, 0, 0, 0));
  PetscCall(PetscBLASIntCast(in->nx, &bn));
  PetscCall(MatDenseGetLDA(P, &lda));
  PetscCall(MatDenseGetArrayRead(P, &p));
  for (PetscInt c = 0; c < in->nx; c++) PetscCall(PetscArraycpy(&in->lu[c * in->nx], &p[c * lda], in->nx));
  PetscCall(MatDenseRestoreArrayRead(P, &p));
  PetscCallBLAS("LAPACKgetrf", LAPACKgetrf_(&bn, &bn, in->lu, &bn, in->lupiv, &info));
  PetscCall(PetscLogFlops(2.0 * in->nx * in->nx * in->nx / 3.0));
  PetscCall(PetscLogEventEnd(in->ev_hfac, 0, 0, 0, 0));
  if (info) PetscCall(PCSetFailedReason(pc, PC_FACTOR_NUMERIC_ZEROPIVOT));
  PetscFunctionReturn(0);
}

static PetscErrorCode HostLUApply(PC pc, Vec b, Vec x)
{
  Integrator   in;
  PetscScalar *px;
  PetscBLASInt bn, bone = 1, info;

  PetscFunctionBeginUser;
  PetscCall(PCShellGetContext(pc, &in));
  PetscCall(PetscLogEventBegin(in->ev_hsol, 0, 0, 0, 0));
  PetscCall(PetscBLASIntCast(in->nx, &bn));
  PetscCall(VecCopy(b, x));
  PetscCall(VecGetArray(x, &px));
  PetscCallBLAS("LAPACKgetrs", LAPACKgetrs_("N", &bn, &bone, in->lu, &bn, in->lupiv, px, &bn, &info));
  PetscCall(VecRestoreArray(x, &px));
  PetscCall(PetscLogFlops(2.0 * in->nx * in->nx));
  PetscCall(PetscLogEventEnd(in->ev_hsol, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

/* HostLU for the adaptive TS when it is Rodas5P with the LU that the integrator sets (not another -integ_pc_type) */
static PetscErrorCode UseHostLU(Integrator in, TS ts)
{
  SNES      snes;
  KSP       ksp;
  PC        pc;
  PetscBool rodas, lu, pre;

  PetscFunctionBeginUser;
  in->host_lu = PETSC_FALSE;
  PetscCall(PetscObjectTypeCompare((PetscObject)ts, "rodas5p", &rodas));
  if (!rodas) PetscFunctionReturn(0);
  PetscCall(TSGetSNES(ts, &snes));
  PetscCall(SNESGetKSP(snes, &ksp));
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PetscObjectTypeCompare((PetscObject)ksp, KSPPREONLY, &pre));
  PetscCall(PetscObjectTypeCompare((PetscObject)pc, PCLU, &lu));
  if (!pre || !lu) PetscFunctionReturn(0);
  PetscCall(PetscFree2(in->lu, in->lupiv));
  PetscCall(PetscMalloc2(in->nx * in->nx, &in->lu, in->nx, &in->lupiv));
  PetscCall(PCSetType(pc, PCSHELL));
  PetscCall(PCShellSetContext(pc, in));
  PetscCall(PCShellSetName(pc, "dense LU (LAPACK getrf/getrs; the factors are kept for the map's tangent)"));
  PetscCall(PCShellSetSetUp(pc, HostLUSetUp));
  PetscCall(PCShellSetApply(pc, HostLUApply));
  in->host_lu = PETSC_TRUE;
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorCaptureLinearization(Integrator in, IntegratorLinearization L, size_t max_bytes)
{
  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  in->capture       = L;
  in->capture_bytes = max_bytes;
  if (L) PetscCall(IntegratorLinearizationCaptureBegin(L, max_bytes)); /* incomplete until a run captures it whole */
  PetscFunctionReturn(0);
}

static PetscErrorCode UseDeviceStep(Integrator in, TS ts)
{
  SNES snes;
  KSP  ksp;
  PC   pc;

  PetscFunctionBeginUser;
  PetscCall(TSGetSNES(ts, &snes));
  PetscCall(SNESGetKSP(snes, &ksp));
  PetscCall(KSPSetType(ksp, KSPPREONLY));
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PCSetType(pc, PCSHELL));
  PetscCall(PCShellSetContext(pc, in));
  PetscCall(PCShellSetName(pc, in->fil->step_solver == FILAMENT_STEP_SOLVER_INVERSE
                                   ? "device step: inverse kept by Newton-Schulz (cuBLAS), checked solves"
                                   : "device step: dense LU (cuSOLVER)"));
  PetscCall(PCShellSetSetUp(pc, DeviceStepSetUp));
  PetscCall(PCShellSetApply(pc, DeviceStepApply));
  {
    PetscErrorCode (*set)(TS, TSRodas5PStagesFn, void *) = NULL;
    PetscCall(PetscObjectQueryFunction((PetscObject)ts, "TSRodas5PSetStages_C", &set));
    if (set) PetscCall(set(ts, DeviceStages, in)); /* a Rodas5P TS */
  }
  PetscFunctionReturn(0);
}

/* Explicit types get the RHS form, all others the implicit form. */
static PetscErrorCode AttachProblem(Integrator in, TS ts)
{
  TSType    type;
  PetscBool expl;
  Mat       J = ts == in->ts ? in->J : in->Jf;

  PetscFunctionBeginUser;
  PetscCall(TSGetType(ts, &type));
  PetscCall(PetscStrInList(type, "rk,euler,ssp,mprk", ',', &expl));
  if (ts == in->ts) in->is_explicit = expl;
  if (expl) {
    PetscCall(TSSetRHSFunction(ts, NULL, RHSFunction, in));
    PetscCall(TSSetRHSJacobian(ts, J, J, RHSJacobian, in));
  } else {
    PetscCall(TSSetIFunction(ts, NULL, IFunction, in));
    PetscCall(TSSetIJacobian(ts, J, J, IJacobian, in));
  }
  PetscFunctionReturn(0);
}

static PetscErrorCode PreStep(TS ts)
{
  Integrator in;

  PetscFunctionBeginUser;
  PetscCall(TSGetApplicationContext(ts, &in));
  PetscCall(TSGetTime(ts, &in->tpre));
  PetscCall(TSGetTimeStep(ts, &in->hpre));
  if (in->step_monitor && ts == in->ts) {
    Vec                X;
    const PetscScalar *x;
    PetscCall(TSGetSolution(ts, &X));
    PetscCall(VecGetArrayRead(X, &x));
    PetscCall(ToLab(in, x, in->Rpre));
    PetscCall(VecRestoreArrayRead(X, &x));
  }
  PetscFunctionReturn(0);
}

/* Records accepted step sizes (the size the step was taken with, so that the replay is bitwise: t + (t1 - t)
   need not equal t1 - t0 in floating point; after a rejection inside TSStep the difference of times is used);
   also checks that the state stays finite so that no NaN ever reaches a file. */
static PetscErrorCode RecordStep(TS ts)
{
  Integrator in;
  PetscReal  t, nrm, h;
  Vec        X;

  PetscFunctionBeginUser;
  PetscCall(TSGetApplicationContext(ts, &in));
  PetscCall(TSGetTime(ts, &t));
  PetscCall(TSGetSolution(ts, &X));
  PetscCall(VecNorm(X, NORM_INFINITY, &nrm));
  if (PetscIsInfOrNanReal(nrm)) {
    PetscCall(TSSetConvergedReason(ts, TS_DIVERGED_NONLINEAR_SOLVE));
    PetscFunctionReturn(0);
  }
  if (ts != in->ts) PetscFunctionReturn(0);
  {
    PetscErrorCode (*taken)(TS, PetscReal *) = NULL;
    PetscCall(PetscObjectQueryFunction((PetscObject)ts, "TSGetStepTaken_C", &taken));
    if (taken) PetscCall(taken(ts, &h)); /* rodas5p reports the step it took, also after rejections */
    else h = in->tpre + in->hpre == t ? in->hpre : t - in->tpre;
  }
  if (nrm > 1e8) { /* positions 1e8 L from the origin: bond vectors keep < 8 digits; stop, Diagnose() says why */
    const PetscScalar *x;
    PetscReal          rmax = 0;
    PetscCall(VecGetArrayRead(X, &x));
    for (PetscInt i = 0; i < in->n; i++) rmax = PetscMax(rmax, PetscAbsReal(x[i]));
    PetscCall(VecRestoreArrayRead(X, &x));
    if (rmax > 1e8) {
      PetscCall(TSSetConvergedReason(ts, TS_DIVERGED_STEP_REJECTED));
      PetscFunctionReturn(0);
    }
  }
  if (in->cfg.max_strain > 0 || in->monitor_summary) {
    const PetscScalar *x;
    PetscReal          strain;
    PetscCall(VecGetArrayRead(X, &x));
    PetscCall(FilamentBondStrain(in->fil, x, &strain));
    if (in->monitor_summary) {
      PetscReal dmin;
      PetscCall(FilamentMinDistance(in->fil, x, &dmin));
      in->run.dtmin  = PetscMin(in->run.dtmin, h);
      in->run.dtmax  = PetscMax(in->run.dtmax, h);
      in->run.strain = PetscMax(in->run.strain, strain);
      in->run.dmin   = PetscMin(in->run.dmin, dmin);
    }
    PetscCall(VecRestoreArrayRead(X, &x));
    if (in->cfg.max_strain > 0 && strain > in->cfg.max_strain) { /* stop here; IntegratorIntegrate() diagnoses it */
      in->strain_stop = PETSC_TRUE;
      in->stop_strain = strain;
      in->stop_t      = t;
      PetscCall(TSSetConvergedReason(ts, TS_DIVERGED_STEP_REJECTED));
      PetscFunctionReturn(0);
    }
  }
  if (in->nsteps == in->maxsteps) {
    PetscReal *tmp;
    in->maxsteps = PetscMax(2 * in->maxsteps, 1024);
    PetscCall(PetscMalloc1(in->maxsteps, &tmp));
    if (in->nsteps) PetscCall(PetscArraycpy(tmp, in->tsteps, in->nsteps));
    PetscCall(PetscFree(in->tsteps));
    in->tsteps = tmp;
  }
  in->tsteps[in->nsteps++] = h;
  if (in->capture && in->host_lu) { /* the step just accepted, with the factors its stages used */
    PetscErrorCode (*stages)(TS, Vec *, const Vec **, const Vec **) = NULL;
    Vec                X0;
    const Vec         *U, *F;
    const PetscScalar *x0, *u[INTEGRATOR_RODAS5P_STAGES], *f[INTEGRATOR_RODAS5P_STAGES];
    PetscCall(PetscObjectQueryFunction((PetscObject)ts, "TSRodas5PGetStages_C", &stages));
    PetscCheck(stages, PETSC_COMM_SELF, PETSC_ERR_PLIB, "the capture of the tangent needs the Rodas5P TS");
    PetscCall(stages(ts, &X0, &U, &F));
    PetscCall(VecGetArrayRead(X0, &x0));
    for (PetscInt i = 0; i < INTEGRATOR_RODAS5P_STAGES; i++) PetscCall(VecGetArrayRead(U[i], &u[i]));
    for (PetscInt i = 0; i < INTEGRATOR_RODAS5P_STAGES; i++) PetscCall(VecGetArrayRead(F[i], &f[i]));
    PetscCall(IntegratorLinearizationCaptureStep(in->capture, h, x0, u, f, in->lu, in->lupiv));
    for (PetscInt i = 0; i < INTEGRATOR_RODAS5P_STAGES; i++) PetscCall(VecRestoreArrayRead(F[i], &f[i]));
    for (PetscInt i = 0; i < INTEGRATOR_RODAS5P_STAGES; i++) PetscCall(VecRestoreArrayRead(U[i], &u[i]));
    PetscCall(VecRestoreArrayRead(X0, &x0));
  }
  if (in->step_monitor) {
    const PetscScalar *x;
    PetscCall(VecGetArrayRead(X, &x));
    PetscCall(ToLab(in, x, in->wr)); /* the monitor gets lab positions */
    PetscCall(in->step_monitor(in->step_ctx, in->tpre, in->Rpre, t, in->wr));
    PetscCall(VecRestoreArrayRead(X, &x));
  }
  PetscFunctionReturn(0);
}

/* f(ctx, t0, R0, t1, R1) after every accepted step of IntegratorIntegrate() (not of the frozen replay), with the
   filament state at both ends of the step; NULL removes it. */
PetscErrorCode IntegratorSetStepMonitor(Integrator in, IntegratorStepMonitor f, void *ctx)
{
  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  in->step_monitor = f;
  in->step_ctx     = ctx;
  if (f && !in->Rpre) PetscCall(PetscMalloc1(in->n, &in->Rpre));
  PetscFunctionReturn(0);
}

static PetscErrorCode MonitorStep(TS ts, PetscInt step, PetscReal t, Vec X, void *ctx)
{
  Integrator         in = (Integrator)ctx;
  const PetscScalar *x;
  PetscReal          strain, dmin, eb, es, dt;

  PetscFunctionBeginUser;
  if (step % in->monitor_stride) PetscFunctionReturn(0);
  PetscCall(TSGetTimeStep(ts, &dt));
  PetscCall(VecGetArrayRead(X, &x));
  PetscCall(FilamentBondStrain(in->fil, x, &strain));
  PetscCall(FilamentMinDistance(in->fil, x, &dmin));
  PetscCall(FilamentEnergy(in->fil, x, &eb, &es));
  PetscCall(VecRestoreArrayRead(X, &x));
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "  integ step %5" PetscInt_FMT
                        " t %.6e dt %.3e  max bond strain %.3e  min distance/d %.3f  E_bend %.6e E_stretch %.3e\n",
                        step, (double)t, (double)dt, (double)strain, (double)dmin, (double)eb, (double)es));
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorCreate(Filament fil, Integrator *integ)
{
  Integrator in;

  PetscFunctionBeginUser;
  PetscCall(IntegratorRegisterAll());
  PetscCall(PetscCalloc1(1, &in));
  in->fil = fil;
  PetscCall(IntegratorCommonDefaults(&in->cfg));
  in->monitor_stride = 1;
  in->frame_req      = INTEGRATOR_FRAME_AUTO;
  PetscCall(PetscLogEventRegister("FilRHS", TS_CLASSID, &in->ev_rhs));
  PetscCall(PetscLogEventRegister("FilJacobian", TS_CLASSID, &in->ev_jac));
  PetscCall(PetscLogEventRegister("DeviceStepFactor", TS_CLASSID, &in->ev_fac));
  PetscCall(PetscLogEventRegister("DeviceStepSolve", TS_CLASSID, &in->ev_sol));
  PetscCall(PetscLogEventRegister("StepLUFactor", TS_CLASSID, &in->ev_hfac));
  PetscCall(PetscLogEventRegister("StepLUSolve", TS_CLASSID, &in->ev_hsol));
  PetscCall(PetscLogEventRegister("DeviceStages", TS_CLASSID, &in->ev_stages));
  {
    PetscReal gamma;
    PetscCall(IntegratorRodas5PTableau(&in->rk_s, &gamma, in->rk_a, in->rk_C, in->rk_m));
  }
  in->resident = PETSC_TRUE;
  in->graph    = PETSC_TRUE;
  in->tangent_device = PETSC_FALSE; /* opt-in until it has been checked on a GPU (test_tangent_device) */
  PetscCall(TSCreate(PETSC_COMM_SELF, &in->ts));
  PetscCall(TSCreate(PETSC_COMM_SELF, &in->frozen));
  *integ = in;
  PetscFunctionReturn(0);
}

/* Defaults: Rodas5P, 5th-order stiffly accurate L-stable Rosenbrock (TS type rodas5p, src/rodas5p.c), with the exact
   Jacobian and a dense LU, chosen by the work-precision measurement in bench/RESULTS.md (at N = 128 and 256 it needs
   ~2x fewer steps than RODASP for a smaller map error). Tolerances rtol = atol = 5e-11: the state is positions in
   units of L, so the error is controlled in L; this is the cheapest setting measured that keeps the N = 256 map error
   below 1e-8 (9.0e-9 in 1740 steps, against 5.7e-9 in 2406 at rtol 1e-10, atol 1e-12, whose atol holds the
   near-zero coordinates 100x tighter for nothing; bench/ck_ratio.sh with CK_ATOLS="", bench/RESULTS.md).
   -integ_ts_type rosw selects RODASP unless -integ_ts_rosw_type says otherwise. The command line overrides all of it.
 */
PetscErrorCode IntegratorTSDefaults(TS ts)
{
  PetscFunctionBeginUser;
  PetscCall(TSSetOptionsPrefix(ts, "integ_"));
  PetscCall(TSSetProblemType(ts, TS_NONLINEAR));
  PetscCall(TSSetType(ts, "rodas5p"));
  PetscCall(TSSetTolerances(ts, 5e-11, NULL, 5e-11, NULL));
  PetscCall(TSSetMaxSteps(ts, 2000000));
  PetscCall(TSSetExactFinalTime(ts, TS_EXACTFINALTIME_MATCHSTEP));
  PetscFunctionReturn(0);
}

static PetscErrorCode ConfigureTS(Integrator in, TS ts)
{
  SNES snes;
  KSP  ksp;
  PC   pc;

  PetscFunctionBeginUser;
  PetscCall(IntegratorTSDefaults(ts));
  PetscCall(TSSetApplicationContext(ts, in));
  /* an implicit type whose Newton solve fails on a step (BDF, ARKIMEX at loose tolerance in the buckling phase)
     retries it with a smaller step instead of aborting TSSolve; a collapse is then diagnosed by Diagnose() */
  if (ts == in->ts) PetscCall(TSSetMaxSNESFailures(ts, -1));
  PetscCall(TSGetSNES(ts, &snes));
  PetscCall(SNESGetKSP(snes, &ksp));
  PetscCall(KSPSetType(ksp, KSPPREONLY));
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PCSetType(pc, PCLU));
  PetscCall(TSSetPreStep(ts, PreStep));
  PetscCall(TSSetPostStep(ts, RecordStep));
  PetscFunctionReturn(0);
}

/* -integ_ts_type rosw without -integ_ts_rosw_type means RODASP (PETSc's own default is ra34pw2); after TSSetFromOptions
 */
PetscErrorCode IntegratorTSDefaultRosW(TS ts)
{
  PetscBool isrosw, given;

  PetscFunctionBeginUser;
  PetscCall(PetscObjectTypeCompare((PetscObject)ts, TSROSW, &isrosw));
  PetscCall(PetscOptionsHasName(NULL, "integ_", "-ts_rosw_type", &given));
  if (isrosw && !given) PetscCall(TSRosWSetType(ts, "rodasp"));
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorCommonDefaults(IntegratorCommon *c)
{
  PetscFunctionBeginUser;
  c->dt0        = 1e-6;
  c->max_strain = 10;
  c->jactype    = INTEGRATOR_JACOBIAN_AUTO; /* emulate and solver: the filament's, taken when the options are read */
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorCommonRead(PetscOptionItems *PetscOptionsObject, IntegratorCommon *c)
{
  PetscFunctionBeginUser;
  PetscCall(OFOptionsReal("-dt0", "First step of every integration, in units of 1/S (> 0)", "", c->dt0, &c->dt0, NULL));
  PetscCall(OFOptionsReal("-max_strain",
                          "Stop with a diagnosis when a bond is strained more than this, |b|/a - 1 (>= 0; 0: no limit)",
                          "", c->max_strain, &c->max_strain, NULL));
  PetscCall(PetscOptionsBool("-jacobian_emulate",
                             "Tests: with -integ_jacobian_type cuda, run the device step on the host (its kernels' "
                             "code, BLAS and LAPACK) where there is no GPU",
                             "", c->emulate, &c->emulate, NULL));
  PetscCall(OFOptionsEnum("-step_solver",
                          "With -integ_jacobian_type cuda, the device step's solves: lu (cuSOLVER getrf/getrs) or "
                          "inverse (an inverse kept by Newton-Schulz GEMMs, solves as matrix-vector products, each "
                          "checked to a backward error of 1e-14 and done by the LU if it misses)",
                          "", FilamentStepSolvers, (PetscEnum)c->solver, (PetscEnum *)&c->solver, NULL));
  PetscCall(OFOptionsEnum("-jacobian_type",
                          "Where an implicit step's Jacobian is assembled, factored and solved: cpu (PETSc dense LU), "
                          "cuda (on the GPU; error without one) or auto (where the velocity runs, -mobility_type)",
                          "", IntegratorJacobianTypes, (PetscEnum)c->jactype, (PetscEnum *)&c->jactype, NULL));
  PetscCheck(c->dt0 > 0 && PetscIsNormalReal(c->dt0), PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-integ_dt0 %g: must be a finite number > 0", (double)c->dt0);
  PetscCheck(c->max_strain >= 0 && PetscIsNormalReal(c->max_strain + 1), PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-integ_max_strain %g: must be a finite number >= 0 (0: no limit)", (double)c->max_strain);
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorCommonApply(const IntegratorCommon *c, Filament f)
{
  PetscFunctionBeginUser;
  f->step_emulate = c->emulate;
  PetscCall(FilamentCUDAStepSetSolver(f, c->solver));
  PetscFunctionReturn(0);
}

/* Reads the options (-integ_*, and the TS's own through TSSetFromOptions); IntegratorSetUp() resolves the frame and
   the backends, allocates and attaches the problem, and every operation calls it when it has not run since. */
PetscErrorCode IntegratorSetFromOptions(Integrator in)
{
  IntegratorFrame frame;

  PetscFunctionBeginUser;
  frame = in->frame_req;
  PetscOptionsBegin(PETSC_COMM_SELF, "integ_", "Time integration of the filament", "Integrator");
  PetscCall(OFOptionsEnum("-frame",
                          "Axes of the integration: lab; corotating (planar, CPU velocity and step: axes that turn "
                          "about the origin with the filament's least-squares rotation, in which a straight filament "
                          "stays straight to rounding and the default takes ~35 % fewer steps, bench/RESULTS.md); "
                          "auto: corotating for a planar filament in the periodic shear on the CPU, lab otherwise",
                          "", IntegratorFrames, (PetscEnum)frame, (PetscEnum *)&frame, NULL));
  PetscCall(PetscOptionsBool("-monitor", "Print bond strain, minimum distance, energies and step size at every step",
                             "", in->monitor, &in->monitor, NULL));
  PetscCall(OFOptionsInt("-monitor_stride", "With -integ_monitor, print only every k-th accepted step (>= 1)", "",
                         in->monitor_stride, &in->monitor_stride, NULL));
  PetscCall(PetscOptionsBool(
      "-monitor_summary",
      "One line per integration: steps, rejections, step-size range, max bond strain, min bead distance, energies", "",
      in->monitor_summary, &in->monitor_summary, NULL));
  PetscCall(PetscOptionsBool("-step_resident",
                             "With the device step's inverse solver and Rodas5P, run a step's stages on the device "
                             "(one transfer each way a step; 0: a transfer each way a stage)",
                             "", in->resident, &in->resident, NULL));
  PetscCall(PetscOptionsBool("-step_graph",
                             "With -integ_step_resident on a GPU, launch a step's stages as one CUDA graph (captured "
                             "once; 0: kernel by kernel)",
                             "", in->graph, &in->graph, NULL));
  PetscCall(PetscOptionsBool("-tangent_device",
                             "With the device step, the map's tangent in blocks (the monodromy) on the device too "
                             "(assembly, GEMMs and solves there; default: on the CPU)",
                             "", in->tangent_device, &in->tangent_device, NULL));
  in->cfg.emulate = in->fil->step_emulate; /* the filament's settings are the defaults */
  in->cfg.solver  = in->fil->step_solver;
  PetscCall(OFOptionsCall(IntegratorCommonRead(PetscOptionsObject, &in->cfg)));
  PetscOptionsEnd();
  in->frame_req = frame;
  PetscCheck(in->monitor_stride >= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-integ_monitor_stride %" PetscInt_FMT ": must be >= 1", in->monitor_stride);
  PetscCall(ConfigureTS(in, in->ts));
  PetscCall(ConfigureTS(in, in->frozen));
  PetscCall(TSSetFromOptions(in->ts));
  PetscCall(TSSetFromOptions(in->frozen));
  PetscCall(IntegratorTSDefaultRosW(in->ts));
  PetscCall(IntegratorTSDefaultRosW(in->frozen));
  {
    PetscReal rtol, atol;
    PetscCall(IntegratorGetTolerances(in, &rtol, &atol));
    PetscCheck(rtol >= 0 && atol >= 0 && rtol + atol > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
               "-integ_ts_rtol %g -integ_ts_atol %g: tolerances must be >= 0 and not both zero", (double)rtol,
               (double)atol);
  }
  in->options_read = PETSC_TRUE;
  in->setup        = PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorSetUp(Integrator in)
{
  TSAdapt              adapt;
  IntegratorFrame      frame = in->frame_req;
  FilamentMobilityType mt;
  PetscBool            device_step; /* -integ_jacobian_type asks for the device step (implicit methods only) */

  PetscFunctionBeginUser;
  if (in->setup) PetscFunctionReturn(0);
  if (!in->options_read) PetscCall(IntegratorSetFromOptions(in));
  PetscCall(FilamentSetUp(in->fil));
  PetscCall(FilamentGetStateSize(in->fil, &in->n));
  PetscCall(IntegratorCommonApply(&in->cfg, in->fil));
  PetscCall(FilamentGetMobilityType(in->fil, &mt));
  device_step = (PetscBool)(in->cfg.jactype == INTEGRATOR_JACOBIAN_CUDA ||
                            (in->cfg.jactype == INTEGRATOR_JACOBIAN_AUTO && mt == FILAMENT_MOBILITY_CUDA));
  /* auto: the corotating frame where it is available and pays. Its axes turn about the origin, so a filament carried
     far from it (steady shear, extension: unbounded drift) moves fast in them, and the step control follows that
     motion: those flows keep the lab's. The periodic shear brings the filament back every period. */
  if (frame == INTEGRATOR_FRAME_AUTO) {
    const PetscBool cpu = (PetscBool)(mt == FILAMENT_MOBILITY_CPU && !device_step);
    frame = (in->fil->dim == 2 && in->fil->flow == FILAMENT_FLOW_PERIODIC && cpu) ? INTEGRATOR_FRAME_COROTATING
                                                                                  : INTEGRATOR_FRAME_LAB;
  }
  in->frame = frame;
  if (in->frame == INTEGRATOR_FRAME_COROTATING) {
    PetscCheck(in->fil->dim == 2, PETSC_COMM_SELF, PETSC_ERR_SUP,
               "-integ_frame corotating: planar only (-dim 2), not -dim %" PetscInt_FMT, in->fil->dim);
    PetscCheck(mt == FILAMENT_MOBILITY_CPU, PETSC_COMM_SELF, PETSC_ERR_SUP,
               "-integ_frame corotating: the CPU velocity only, use -mobility_type cpu (or -integ_frame lab)");
  }
  in->nx = in->n + 1 + (in->frame == INTEGRATOR_FRAME_COROTATING);
  PetscCall(VecDestroy(&in->X));
  PetscCall(MatDestroy(&in->J));
  PetscCall(MatDestroy(&in->Jf));
  PetscCall(PetscFree2(in->wv, in->wr));
  PetscCall(PetscMalloc2(in->n, &in->wv, in->n, &in->wr));
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, in->nx, &in->X));
  PetscCall(MatCreateSeqDense(PETSC_COMM_SELF, in->nx, in->nx, NULL, &in->J));
  PetscCall(MatCreateSeqDense(PETSC_COMM_SELF, in->nx, in->nx, NULL, &in->Jf));
  PetscCall(AttachProblem(in, in->ts));
  PetscCall(AttachProblem(in, in->frozen));
  {
    in->jac_cuda = (PetscBool)(!in->is_explicit && device_step);
    PetscCheck(!in->jac_cuda || in->frame == INTEGRATOR_FRAME_LAB, PETSC_COMM_SELF, PETSC_ERR_SUP,
               "-integ_frame corotating: the step matrix is assembled on the CPU only, use -integ_jacobian_type cpu "
               "(or -integ_frame lab)");
    if (in->jac_cuda) { /* after TSSetFromOptions(): the device LU replaces the KSP's PC */
      PetscBool have;
      PetscCall(FilamentCUDAAvailable(&have));
      PetscCheck(have || in->fil->step_emulate, PETSC_COMM_SELF, PETSC_ERR_SUP,
                 "-integ_jacobian_type cuda: no CUDA device is visible to this process (or orbitfind was built without "
                 "CUDA); use -integ_jacobian_type cpu");
      PetscCall(UseDeviceStep(in, in->ts));
      PetscCall(UseDeviceStep(in, in->frozen));
    } else PetscCall(UseHostLU(in, in->ts));
  }
  PetscCall(TSGetAdapt(in->frozen, &adapt));
  PetscCall(TSAdaptSetType(adapt, TSADAPTNONE));
  if (in->monitor) PetscCall(TSMonitorSet(in->ts, MonitorStep, in, NULL));
  in->setup = PETSC_TRUE;
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorGetTolerances(Integrator in, PetscReal *rtol, PetscReal *atol)
{
  PetscReal a, r;

  PetscFunctionBeginUser;
  PetscCall(TSGetTolerances(in->ts, &a, NULL, &r, NULL));
  if (rtol) *rtol = r;
  if (atol) *atol = a;
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorSetTolerances(Integrator in, PetscReal rtol, PetscReal atol)
{
  PetscFunctionBeginUser;
  PetscCall(TSSetTolerances(in->ts, atol, NULL, rtol, NULL));
  PetscCall(TSSetTolerances(in->frozen, atol, NULL, rtol, NULL));
  PetscFunctionReturn(0);
}

/* "type [subtype] rtol r atol a" of a TS, shared with the Ensemble's description */
PetscErrorCode IntegratorTSDescription(TS ts, char *buf, size_t len)
{
  TSType    type;
  PetscReal rtol, atol;
  char      sub[64] = "";

  PetscFunctionBeginUser;
  PetscCall(TSGetType(ts, &type));
  if (!strcmp(type, TSROSW)) {
    TSRosWType t;
    PetscCall(TSRosWGetType(ts, &t));
    PetscCall(PetscSNPrintf(sub, sizeof(sub), " %s", t));
  } else if (!strcmp(type, TSRK)) {
    TSRKType t;
    PetscCall(TSRKGetType(ts, &t));
    PetscCall(PetscSNPrintf(sub, sizeof(sub), " %s", t));
  } else if (!strcmp(type, TSARKIMEX)) {
    TSARKIMEXType t;
    PetscCall(TSARKIMEXGetType(ts, &t));
    PetscCall(PetscSNPrintf(sub, sizeof(sub), " %s", t));
  }
  PetscCall(TSGetTolerances(ts, &atol, NULL, &rtol, NULL));
  PetscCall(PetscSNPrintf(buf, len, "%s%s rtol %g atol %g", type, sub, (double)rtol, (double)atol));
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorGetDescription(Integrator in, char *buf, size_t len)
{
  size_t k;

  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  PetscCall(IntegratorTSDescription(in->ts, buf, len));
  PetscCall(PetscStrlen(buf, &k));
  if (in->jac_cuda)
    PetscCall(PetscSNPrintf(
        buf + k, len - k, ", step matrix and %s %s",
        in->fil->step_solver == FILAMENT_STEP_SOLVER_INVERSE ? "solves by its inverse (Newton-Schulz)" : "LU",
        in->fil->step_emulate ? "emulated on the host" : "on the GPU"));
  PetscCall(PetscStrlen(buf, &k));
  if (in->frame == INTEGRATOR_FRAME_COROTATING) PetscCall(PetscSNPrintf(buf + k, len - k, ", corotating frame"));
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorGetStepSolverSummary(Integrator in, char *buf, size_t len)
{
  FilamentStepStats st;

  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  buf[0] = 0;
  if (!in->jac_cuda) PetscFunctionReturn(0);
  PetscCall(FilamentCUDAStepGetStats(in->fil, &st));
  PetscCall(PetscSNPrintf(
      buf, len,
      "device step (%s): %" PetscInt64_FMT " factors, %" PetscInt64_FMT " inverses from an LU (%" PetscInt64_FMT
      " spared by measuring E^2), %" PetscInt64_FMT " Newton-Schulz updates, %" PetscInt64_FMT
      " solves with %.2f corrections each, %" PetscInt64_FMT " by the LU; %" PetscInt64_FMT
      " steps with resident stages (%" PetscInt64_FMT " handed back, %" PetscInt64_FMT " graphs%s); max ||I - P X||_F "
      "%.2e, max backward error %.2e",
      FilamentStepSolvers[in->fil->step_solver], st.factors, st.fresh, st.rescued, st.updates, st.solves,
      st.solves ? (double)st.corrections / (double)st.solves : 0.0, st.fallbacks, st.steps, st.redone, st.graphs,
      st.graph_error ? ", turned off by a capture error" : "", (double)st.emax, (double)st.bemax));
  PetscFunctionReturn(0);
}

/* Lab positions of the state x: r itself, or Q(theta) r in the turning frame (R may be x) */
static PetscErrorCode ToLab(Integrator in, const PetscReal x[], PetscReal R[])
{
  PetscFunctionBeginUser;
  if (in->frame == INTEGRATOR_FRAME_COROTATING) {
    const PetscReal c = PetscCosReal(x[in->n + 1]), s = PetscSinReal(x[in->n + 1]);
    for (PetscInt i = 0; i < in->fil->N; i++) {
      const PetscReal rx = x[2 * i], ry = x[2 * i + 1];
      R[2 * i]     = c * rx - s * ry;
      R[2 * i + 1] = s * rx + c * ry;
    }
  } else if (R != x) PetscCall(PetscArraycpy(R, x, in->n));
  PetscFunctionReturn(0);
}

static PetscErrorCode LoadState(Integrator in, PetscReal t0, const PetscReal R0[])
{
  PetscScalar *x;

  PetscFunctionBeginUser;
  PetscCall(VecGetArrayWrite(in->X, &x));
  PetscCall(PetscArraycpy(x, R0, in->n));
  x[in->n] = t0;
  if (in->frame == INTEGRATOR_FRAME_COROTATING) x[in->n + 1] = 0; /* the frame starts as the lab's */
  PetscCall(VecRestoreArrayWrite(in->X, &x));
  PetscFunctionReturn(0);
}

static PetscErrorCode StoreState(Integrator in, PetscReal R1[])
{
  const PetscScalar *x;

  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(in->X, &x));
  PetscCall(ToLab(in, x, R1));
  PetscCall(VecRestoreArrayRead(in->X, &x));
  PetscFunctionReturn(0);
}

/* TS counters of rejections and linear iterations accumulate over the TS lifetime: add the increments. */
static PetscErrorCode CollectStats(Integrator in, TS ts, PetscInt steps)
{
  PetscInt   rej, lits, k = ts == in->ts ? 0 : 1;

  PetscFunctionBeginUser;
  PetscCall(TSGetStepRejections(ts, &rej));
  PetscCall(TSGetKSPIterations(ts, &lits));
  in->stats.steps += steps;
  in->stats.rejects += rej - in->rej_seen[k];
  in->stats.solves += lits - in->lits_seen[k];
  in->rej_seen[k]  = rej;
  in->lits_seen[k] = lits;
  in->stats.runs++;
  PetscFunctionReturn(0);
}

/* Why an integration stopped before its end time, and what to change: a PETSc error with one message (the
   drivers then leave no output file under its final name). Four cases: the bond-strain guard, a non-finite state,
   a collapsed step size, and the step budget. */
static PetscErrorCode Diagnose(Integrator in, TS ts, TSConvergedReason reason)
{
  PetscReal          t, dt, strain, dmin, nrm, rmax = 0;
  PetscInt           steps, maxsteps;
  const PetscScalar *x;
  char               desc[256];

  PetscFunctionBeginUser;
  PetscCall(TSGetTime(ts, &t));
  PetscCall(TSGetTimeStep(ts, &dt));
  PetscCall(TSGetStepNumber(ts, &steps));
  PetscCall(TSGetMaxSteps(ts, &maxsteps));
  PetscCall(IntegratorGetDescription(in, desc, sizeof(desc)));
  PetscCall(VecNorm(in->X, NORM_INFINITY, &nrm));
  PetscCall(VecGetArrayRead(in->X, &x));
  PetscCall(FilamentBondStrain(in->fil, x, &strain));
  PetscCall(FilamentMinDistance(in->fil, x, &dmin));
  for (PetscInt i = 0; i < in->n; i++) rmax = PetscMax(rmax, PetscAbsReal(x[i])); /* positions only, not the time */
  PetscCall(VecRestoreArrayRead(in->X, &x));
  /* a filament carried far from the origin (extension flow grows like e^t) loses bond lengths to rounding: that,
     not the springs or the method, is then the cause */
  if (PetscIsNormalReal(rmax) && rmax > 1e6 && strain < 1)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED,
            "time integration stopped at t = %g (%s): the filament is %.3g L from the origin, carried there by the "
            "flow, and its bond vectors (differences of positions of that size) have lost ~%.0f of 16 digits to "
            "rounding, so strain, forces and step control are noise (max bond strain %.3g). Shorten the run (-periods, "
            "-sigma) or use a flow that does not carry the filament away",
            (double)t,
            in->strain_stop ? "bond strain over -integ_max_strain"
                            : (rmax > 1e8 ? "positions beyond 1e8 L" : TSConvergedReasons[reason]),
            (double)rmax, (double)PetscLog10Real(rmax * (in->fil->N - 1)),
            (double)(in->strain_stop ? in->stop_strain : strain));
  if (ts == in->ts && in->strain_stop)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED,
            "time integration stopped at t = %g: max bond strain %.3g exceeds -integ_max_strain %g (min bead distance "
            "%.3g d). %s",
            (double)in->stop_t, (double)in->stop_strain, (double)in->cfg.max_strain, (double)dmin,
            in->stop_strain > 100 * in->cfg.max_strain
                ? "The strain jumped far past the limit in one step: the integration is unstable (a fixed or too large "
                  "step, or an explicit method on a stiff case): use the default implicit scene (-integ_ts_type "
                  "rodas5p) with adaptive steps"
                : "The springs are too soft for this flow and the chain no longer models an inextensible filament: "
                  "raise the stretching stiffness -K, lower -mu, or raise -integ_max_strain (0: no limit)");
  if (PetscIsInfOrNanReal(nrm) || rmax > 1e8)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED,
            "time integration failed at t = %g (step %g) after %" PetscInt_FMT
            " steps: the state %s; nothing non-finite is written. %s",
            (double)t, (double)dt, steps,
            PetscIsInfOrNanReal(nrm)
                ? "became non-finite (NaN or Inf)"
                : "blew up (positions beyond 1e8 L, bonds stretched as much: an instability, not a drift)",
            in->is_explicit
                ? "The explicit method is unstable at this step size on this stiff problem: use the default implicit "
                  "scene (-integ_ts_type rodas5p), or keep the step adaptive and tighten -integ_ts_rtol/-integ_ts_atol"
                : "Tighten -integ_ts_rtol/-integ_ts_atol or lower -integ_dt0; with -integ_ts_adapt_type none, take "
                  "smaller steps");
  if (reason == TS_DIVERGED_STEP_REJECTED || reason == TS_DIVERGED_NONLINEAR_SOLVE)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED,
            "time integration failed at t = %g (step %g): %s; state finite, max bond strain %g, min bead distance %g "
            "d. The step size collapsed or the state became non-finite: the problem is too stiff or too deformed for "
            "this method/tolerance; use the default implicit scene (-integ_ts_type rodas5p) or tighten "
            "-integ_ts_rtol/-integ_ts_atol",
            (double)t, (double)dt, TSConvergedReasons[reason], (double)strain, (double)dmin);
  {
    const PetscReal done = t - in->t0, mean = steps > 0 ? done / steps : 0,
                    need = mean > 0 ? (in->t1 - in->t0) / mean : 0;
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED,
            "time integration stopped at t = %g before the end time: %s (step budget -integ_ts_max_steps exhausted?): "
            "%" PetscInt_FMT " steps (budget %" PetscInt_FMT
            ") of mean size %.3g covered [%g, %g] of [%g, %g], so the interval needs ~%.2g steps with %s. %s",
            (double)t, TSConvergedReasons[reason], steps, maxsteps, (double)mean, (double)in->t0, (double)t,
            (double)in->t0, (double)in->t1, (double)need, desc,
            in->is_explicit
                ? "An explicit method on this stiff case is held at its stability limit whatever the tolerance: use "
                  "the default implicit scene (-integ_ts_type rodas5p), or raise -integ_ts_max_steps"
                : "Loosen -integ_ts_rtol/-integ_ts_atol or raise -integ_ts_max_steps");
  }
}

/* -integ_monitor_summary: one line per integration, also when it is about to be diagnosed as failed. */
static PetscErrorCode MonitorSummary(Integrator in, PetscInt steps)
{
  PetscReal          t, eb, es;
  PetscInt           rej;
  const PetscScalar *x;

  PetscFunctionBeginUser;
  PetscCall(TSGetTime(in->ts, &t));
  PetscCall(TSGetStepRejections(in->ts, &rej));
  PetscCall(VecGetArrayRead(in->X, &x));
  PetscCall(FilamentEnergy(in->fil, x, &eb, &es));
  PetscCall(VecRestoreArrayRead(in->X, &x));
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "  integ summary [%g, %g]: %" PetscInt_FMT " steps (%" PetscInt_FMT
                        " rejected), dt %.3e .. %.3e, max bond strain %.3e, min bead distance %.3f d, E_bend %.6e -> "
                        "%.6e, E_stretch %.3e -> %.3e\n",
                        (double)in->t0, (double)t, steps, rej - in->rej_seen[0], steps ? (double)in->run.dtmin : 0.0,
                        (double)in->run.dtmax, (double)in->run.strain, steps ? (double)in->run.dmin : 0.0,
                        (double)in->run.eb0, (double)eb, (double)in->run.es0, (double)es));
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorIntegrate(Integrator in, PetscReal t0, PetscReal t1, const PetscReal R0[], PetscReal R1[])
{
  TSConvergedReason reason;
  PetscReal         tend;

  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  PetscCall(LoadState(in, t0, R0));
  in->nsteps      = 0;
  in->t0          = t0;
  in->t1          = t1;
  in->strain_stop = PETSC_FALSE;
  in->run.dtmin = PETSC_MAX_REAL, in->run.dtmax = 0, in->run.strain = 0, in->run.dmin = PETSC_MAX_REAL;
  if (in->monitor_summary) PetscCall(FilamentEnergy(in->fil, R0, &in->run.eb0, &in->run.es0));
  PetscCall(TSSetTime(in->ts, t0));
  PetscCall(TSSetStepNumber(in->ts, 0));
  PetscCall(TSSetMaxTime(in->ts, t1));
  PetscCall(TSSetTimeStep(in->ts, PetscMin(in->cfg.dt0, t1 - t0)));
  PetscCall(TSSetSolution(in->ts, in->X));
  in->rej_seen[0] = in->lits_seen[0] =
      0; /* TSSolve() from step 0 resets the TS's rejection and linear-iteration counters */
  if (in->capture && in->host_lu) PetscCall(IntegratorLinearizationCaptureBegin(in->capture, in->capture_bytes));
  PetscCall(TSSolve(in->ts, in->X));
  PetscCall(TSGetConvergedReason(in->ts, &reason));
  PetscCall(TSGetTime(in->ts, &tend));
  {
    PetscInt steps;
    PetscCall(TSGetStepNumber(in->ts, &steps));
    if (in->monitor_summary) PetscCall(MonitorSummary(in, steps)); /* before CollectStats(): rejections of this run */
    PetscCall(CollectStats(in, in->ts, steps));
  }
  if (reason < 0 || tend < t1 - 1e-12 * PetscMax(1, PetscAbsReal(t1))) PetscCall(Diagnose(in, in->ts, reason));
  if (in->capture && in->host_lu) {
    const PetscScalar *x;
    PetscCall(VecGetArrayRead(in->X, &x));
    PetscCall(IntegratorLinearizationCaptureEnd(in->capture, x));
    PetscCall(VecRestoreArrayRead(in->X, &x));
  }
  PetscCall(StoreState(in, R1));
  PetscFunctionReturn(0);
}

/* Replays the step sequence of the last IntegratorIntegrate() from another start. */
PetscErrorCode IntegratorIntegrateFrozen(Integrator in, const PetscReal R0[], PetscReal R1[])
{
  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  PetscCheck(in->nsteps > 0, PETSC_COMM_SELF, PETSC_ERR_ORDER,
             "IntegratorIntegrateFrozen() needs a recorded step sequence: call IntegratorIntegrate() first");
  PetscCall(IntegratorIntegrateSteps(in, in->t0, in->t1, in->nsteps, in->tsteps, R0, R1));
  PetscFunctionReturn(0);
}

/* Replays the step sizes h[0..n-1] from t0 (a copy of an earlier record, IntegratorGetRecord), which end at t1;
   the record itself is left as it is. */
PetscErrorCode IntegratorIntegrateSteps(Integrator in, PetscReal t0, PetscReal t1, PetscInt n, const PetscReal h[],
                                        const PetscReal R0[], PetscReal R1[])
{
  TSConvergedReason reason;

  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  PetscCheck(n > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "IntegratorIntegrateSteps(): no steps to replay");
  PetscCall(LoadState(in, t0, R0));
  PetscCall(TSSetTime(in->frozen, t0));
  PetscCall(TSSetStepNumber(in->frozen, 0));
  PetscCall(TSSetMaxTime(in->frozen, t1));
  PetscCall(TSSetSolution(in->frozen, in->X));
  PetscCall(TSSetUp(in->frozen));
  for (PetscInt k = 0; k < n; k++) {
    PetscCall(TSSetTimeStep(in->frozen, h[k]));
    PetscCall(TSStep(in->frozen));
    PetscCall(TSGetConvergedReason(in->frozen, &reason));
    if (reason < 0) PetscCall(Diagnose(in, in->frozen, reason));
  }
  PetscCall(CollectStats(in, in->frozen, n));
  PetscCall(StoreState(in, R1));
  PetscFunctionReturn(0);
}

/* The record that IntegratorIntegrateFrozen() replays: the interval and the accepted step sizes (owned by in) */
PetscErrorCode IntegratorGetRecord(Integrator in, PetscReal *t0, PetscReal *t1, PetscInt *n, const PetscReal **h)
{
  PetscFunctionBeginUser;
  PetscCheck(in->nsteps > 0, PETSC_COMM_SELF, PETSC_ERR_ORDER,
             "IntegratorGetRecord() needs a recorded step sequence: call IntegratorIntegrate() first");
  *t0 = in->t0;
  *t1 = in->t1;
  *n  = in->nsteps;
  *h  = in->tsteps;
  PetscFunctionReturn(0);
}

/* The frame IntegratorSetFromOptions() takes where -integ_frame is not given (default auto); callers that hand the
   integration to an Ensemble (lab axes only) ask for lab so that both paths integrate the same equations. */
PetscErrorCode IntegratorSetFrame(Integrator in, IntegratorFrame frame)
{
  PetscFunctionBeginUser;
  in->frame_req = frame;
  in->setup     = PETSC_FALSE; /* resolved again by the next operation */
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorGetFrame(Integrator in, IntegratorFrame *frame)
{
  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  *frame = in->frame;
  PetscFunctionReturn(0);
}

/* Whether IntegratorTangentSteps() can differentiate this integrator's steps: Rodas5P steps, whose stages it replays */
PetscErrorCode IntegratorTangentSupported(Integrator in, PetscBool *ok, char why[], size_t len)
{
  TSType type;

  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  PetscCall(TSGetType(in->ts, &type));
  PetscCall(PetscStrcmp(type, "rodas5p", ok));
  if (!*ok)
    PetscCall(PetscSNPrintf(
        why, len, "the tangent differentiates Rodas5P steps (-integ_ts_type rodas5p), not %s: use -orbit_jacobian fd",
        type));
  else if (why) why[0] = '\0';
  PetscFunctionReturn(0);
}

/* Whether the block tangent runs where the device step's matrices are (FilamentCUDATangentSteps): with the device step
   in lab axes, with -integ_tangent_device */
PetscErrorCode IntegratorTangentOnDevice(Integrator in, PetscBool *on)
{
  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  *on = (PetscBool)(in->jac_cuda && in->frame == INTEGRATOR_FRAME_LAB && in->tangent_device);
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorGetStateSize(Integrator in, PetscInt *nx)
{
  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  *nx = in->nx;
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorStateFunction(Integrator in, const PetscReal x[], PetscReal y[])
{
  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  if (in->frame == INTEGRATOR_FRAME_COROTATING) PetscCall(FrameVelocity(in, x, y));
  else {
    PetscCall(FilamentVelocity(in->fil, x[in->n], x, y));
    y[in->n] = 1;
  }
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorStateJacobian(Integrator in, const PetscReal x[], PetscReal J[])
{
  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  if (in->frame == INTEGRATOR_FRAME_COROTATING) PetscCall(FrameStepMatrix(in, x, 0, 1, J));
  else PetscCall(IntegratorStepMatrix(in->fil, x, 0, 1, J));
  PetscFunctionReturn(0);
}

/* dY = J(x) dX for k directions (columns of nx entries), analytic, without forming J: the velocity's product
   (FilamentVelocityJacobianApply()) and the time and frame rows. Co-rotating: with v the velocity in the turning axes,
   c the centroid, S = sum_i (r_i - c) x v_i, mom = sum_i |r_i - c|^2 and Omega = S / mom,
     dv = Jv dr + (dv/dtau) dtau + (dv/dtheta) dtheta,
     dOmega = (sum_i (dr_i - dc) x v_i + (r_i - c) x dv_i - 2 Omega sum_i (r_i - c).(dr_i - dc)) / mom,
     d(r')_i = dv_i - dOmega E r_i - Omega E dr_i,   d(tau') = 0,   d(theta') = dOmega. */
PetscErrorCode IntegratorStateJacobianApply(Integrator in, const PetscReal x[], PetscInt k, const PetscReal dX[],
                                            PetscReal dY[])
{
  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  PetscCall(IntegratorStateJacobianApplyAt(in, x, NULL, k, dX, dY));
  PetscFunctionReturn(0);
}

/* IntegratorStateJacobianApply() where the caller has f = IntegratorStateFunction(x) (NULL: computed here): the
   co-rotating rows need the velocity at x, v_i = f_i + Omega E r_i with Omega = f[n + 1], and the stored tangent
   has it from the base step, which saves a velocity evaluation a product. */
PetscErrorCode IntegratorStateJacobianApplyAt(Integrator in, const PetscReal x[], const PetscReal f[], PetscInt k,
                                              const PetscReal dX[], PetscReal dY[])
{
  const PetscInt n = in->n, nx = in->nx, N = in->fil->N;

  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  if (in->frame != INTEGRATOR_FRAME_COROTATING) {
    PetscReal dG[9];
    const PetscInt dim = in->fil->dim;
    PetscCall(FilamentVelocityJacobianApply(in->fil, x[n], x, k, nx, dX, dY));
    PetscCall(FilamentFlowGradientRate(in->fil, x[n], dG));
    for (PetscInt q = 0; q < k; q++) {
      const PetscReal dt = dX[q * nx + n];
      PetscReal      *y = &dY[q * nx];
      if (dt != 0)
        for (PetscInt i = 0; i < N; i++)
          for (PetscInt a = 0; a < dim; a++)
            for (PetscInt b = 0; b < dim; b++) y[i * dim + a] += dt * dG[a * 3 + b] * x[i * dim + b];
      y[n] = 0;
    }
    PetscFunctionReturn(0);
  }
  {
    PetscReal *v = in->wv, G[9], Gt[9], Gth[9], cx = 0, cy = 0, S = 0, mom = 0, Om;
    if (f)
      for (PetscInt i = 0; i < N; i++) {
        v[2 * i]     = f[2 * i] - f[n + 1] * x[2 * i + 1];
        v[2 * i + 1] = f[2 * i + 1] + f[n + 1] * x[2 * i];
      }
    else PetscCall(FilamentVelocityInFrame(in->fil, x[n], x[n + 1], x, v));
    PetscCall(FilamentVelocityJacobianApplyInFrame(in->fil, x[n], x[n + 1], x, k, nx, dX, dY));
    PetscCall(FilamentFlowGradientInFrame(in->fil, x[n], x[n + 1], G, Gt, Gth));
    for (PetscInt i = 0; i < N; i++) cx += x[2 * i], cy += x[2 * i + 1];
    cx /= N, cy /= N;
    for (PetscInt i = 0; i < N; i++) {
      const PetscReal ex = x[2 * i] - cx, ey = x[2 * i + 1] - cy;
      S += ex * v[2 * i + 1] - ey * v[2 * i];
      mom += ex * ex + ey * ey;
    }
    Om = S / mom;
    for (PetscInt q = 0; q < k; q++) {
      const PetscReal *d = &dX[q * nx], dtau = d[n], dth = d[n + 1];
      PetscReal       *y = &dY[q * nx], dcx = 0, dcy = 0, dS = 0, dmom = 0, dOm;
      for (PetscInt i = 0; i < N; i++) {
        const PetscReal rx = x[2 * i], ry = x[2 * i + 1];
        y[2 * i] += dtau * (Gt[0] * rx + Gt[1] * ry) + dth * (Gth[0] * rx + Gth[1] * ry);
        y[2 * i + 1] += dtau * (Gt[3] * rx + Gt[4] * ry) + dth * (Gth[3] * rx + Gth[4] * ry);
        dcx += d[2 * i], dcy += d[2 * i + 1];
      }
      dcx /= N, dcy /= N;
      for (PetscInt i = 0; i < N; i++) {
        const PetscReal ex = x[2 * i] - cx, ey = x[2 * i + 1] - cy, dex = d[2 * i] - dcx, dey = d[2 * i + 1] - dcy;
        dS += dex * v[2 * i + 1] - dey * v[2 * i] + ex * y[2 * i + 1] - ey * y[2 * i];
        dmom += 2 * (ex * dex + ey * dey);
      }
      dOm = (dS - Om * dmom) / mom;
      for (PetscInt i = 0; i < N; i++) {
        y[2 * i] += dOm * x[2 * i + 1] + Om * d[2 * i + 1];
        y[2 * i + 1] -= dOm * x[2 * i] + Om * d[2 * i];
      }
      y[n]     = 0;
      y[n + 1] = dOm;
    }
  }
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorGetRecordedSteps(Integrator in, PetscInt *n)
{
  PetscFunctionBeginUser;
  *n = in->nsteps;
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorGetStats(Integrator in, IntegratorStats *s)
{
  PetscFunctionBeginUser;
  *s = in->stats;
  PetscFunctionReturn(0);
}

/* Work done for this integrator's filament elsewhere (the Strobe's batched replays, src/strobe.c) joins its totals. */
PetscErrorCode IntegratorAddStats(Integrator in, const IntegratorStats *s)
{
  PetscFunctionBeginUser;
  in->stats.steps += s->steps;
  in->stats.rejects += s->rejects;
  in->stats.rhs += s->rhs;
  in->stats.jac += s->jac;
  in->stats.solves += s->solves;
  in->stats.runs += s->runs;
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorGetFilament(Integrator in, Filament *f)
{
  PetscFunctionBeginUser;
  *f = in->fil;
  PetscFunctionReturn(0);
}

/* OpenBLAS's name for the kernels it chose (NULL with another BLAS): a weak reference, bound at run time if the
   BLAS behind -lblas is OpenBLAS. */
extern char *openblas_get_corename(void) __attribute__((weak));

PetscErrorCode IntegratorView(Integrator in, PetscViewer v)
{
  char desc[256];

  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  PetscCall(IntegratorGetDescription(in, desc, sizeof(desc)));
  PetscCall(PetscViewerASCIIPrintf(v, "Integrator: %s, exact final time, first step %g\n", desc, (double)in->cfg.dt0));
  if (!in->is_explicit && !in->jac_cuda && openblas_get_corename) {
    /* the dense LU is half of an implicit step: say which kernels it gets. Debian 12's OpenBLAS 0.3.21 takes an AMD
       Zen 4 for a Haswell; its AVX-512 kernels factor 20 % faster there (bench/RESULTS.md). */
    const char *core = openblas_get_corename();
    PetscBool   avx512 = PETSC_FALSE, pre512; /* pre512: kernels written for CPUs without AVX-512 */
#if defined(__x86_64__) && defined(__GNUC__)
    avx512 = (PetscBool)__builtin_cpu_supports("avx512f");
#endif
    PetscCall(PetscStrInList(core, "Haswell,Zen,Sandybridge,Nehalem,Prescott,Core2,Penryn,Dunnington", ',', &pre512));
    PetscCall(PetscViewerASCIIPrintf(
        v, "  dense LU: OpenBLAS, %s kernels%s\n", core,
        avx512 && pre512 ? " on a CPU with AVX-512 (OPENBLAS_CORETYPE=SkylakeX may be faster: test it before use)"
                         : ""));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorDestroy(Integrator *integ)
{
  Integrator in = *integ;

  PetscFunctionBeginUser;
  if (!in) PetscFunctionReturn(0);
  PetscCall(TSDestroy(&in->ts));
  PetscCall(TSDestroy(&in->frozen));
  PetscCall(VecDestroy(&in->X));
  PetscCall(MatDestroy(&in->J));
  PetscCall(MatDestroy(&in->Jf));
  PetscCall(PetscFree(in->tsteps));
  PetscCall(PetscFree(in->Rpre));
  PetscCall(PetscFree2(in->wv, in->wr));
  PetscCall(PetscFree2(in->lu, in->lupiv));
  PetscCall(PetscFree(in));
  *integ = NULL;
  PetscFunctionReturn(0);
}

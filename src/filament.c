/* Filament: parameters, elastic energy and forces, Rotne-Prager-Yamakawa mobility, background flow,
   the velocity (ODE right-hand side) and its exact Jacobian, curvature maps, initial states.
   Units: L = 1, time 1/S, 8 pi eta = 1, so B = 1/mu, a = 1/(N-1), d = d_over_a a, H = K B/d^2. */
#include <private/filamentimpl.h>
#include <private/options.h>

const char *const FilamentFlows[] = {"periodic", "steady", "extension", "none", "FilamentFlow", "FILAMENT_FLOW_", NULL};
const char *const FilamentHydros[]        = {"rpy", "local", "FilamentHydro", "FILAMENT_HYDRO_", NULL};
/* -mobility_type auto: the GPU from this N up, where one period on it (lab axes, the device step) is faster than on a
   core of a 2-core VM in the corotating frame (bench/RESULTS.md, the GPU section) */
#define FILAMENT_CUDA_AUTO_MIN_N 192

const char *const FilamentStepSolvers[]   = {"lu", "inverse", "FilamentStepSolver", "FILAMENT_STEP_SOLVER_", NULL};
const char *const FilamentMobilityTypes[] = {"cpu", "cuda", "auto", "FilamentMobilityType", "FILAMENT_MOBILITY_", NULL};

static const FilamentOps FilamentOpsCPU; /* below, with the CPU velocity */

PetscErrorCode FilamentCreate(MPI_Comm comm, Filament *fil)
{
  Filament f;

  PetscFunctionBeginUser;
  PetscCall(PetscCalloc1(1, &f));
  f->comm              = comm;
  f->N                 = 256;
  f->dim               = 2;
  f->mu                = 0.84e6;
  f->sigma             = 0.75;
  f->K                 = 16.0;
  f->d_over_a          = 1.0;
  f->flow              = FILAMENT_FLOW_PERIODIC;
  f->hydro             = FILAMENT_HYDRO_RPY;
  f->mobtype           = FILAMENT_MOBILITY_CPU;
  f->step_solver       = FILAMENT_STEP_SOLVER_INVERSE; /* 2.7x the LU a period at N = 256 on an H100 */
  f->ops               = &FilamentOpsCPU;
  f->init_angle        = PETSC_PI / 2;
  f->init_perturb      = 1e-3;
  f->init_perturb_mode = 2;
  *fil                 = f;
  PetscFunctionReturn(0);
}

/* A filament with f's model (beads, parameters, flow, hydrodynamics, backend, start), set up, with its own work space
   and device contexts: for an ensemble of copies of one filament (Strobe's batched central differences). */
PetscErrorCode FilamentDuplicate(Filament f, Filament *g)
{
  Filament h;

  PetscFunctionBeginUser;
  PetscCall(FilamentCreate(f->comm, &h));
  h->N                 = f->N;
  h->dim               = f->dim;
  h->mu                = f->mu;
  h->sigma             = f->sigma;
  h->K                 = f->K;
  h->d_over_a          = f->d_over_a;
  h->flow              = f->flow;
  h->hydro             = f->hydro;
  h->mobtype           = f->mobtype;
  h->init_angle        = f->init_angle;
  h->init_perturb      = f->init_perturb;
  h->init_perturb_mode = f->init_perturb_mode;
  h->paper_units       = f->paper_units;
  h->step_emulate      = f->step_emulate;
  h->step_solver       = f->step_solver;
  PetscCall(FilamentSetUp(h));
  *g = h;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentSetBeads(Filament f, PetscInt N, PetscInt dim)
{
  PetscFunctionBeginUser;
  f->N     = N;
  f->dim   = dim;
  f->setup = PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentSetParameters(Filament f, PetscReal mu, PetscReal sigma, PetscReal K, PetscReal d_over_a)
{
  PetscFunctionBeginUser;
  f->mu       = mu;
  f->sigma    = sigma;
  f->K        = K;
  f->d_over_a = d_over_a;
  f->setup    = PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentSetMu(Filament f, PetscReal mu)
{
  PetscFunctionBeginUser;
  PetscCheck(mu > 0 && PetscIsNormalReal(mu), f->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-mu %g: the elastoviscous number must be a finite number > 0", (double)mu);
  f->mu = mu;
  f->B  = 1.0 / mu;
  f->H  = f->K * f->B / (f->d * f->d);
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentSetFlow(Filament f, FilamentFlow flow)
{
  PetscFunctionBeginUser;
  f->flow = flow;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentSetHydro(Filament f, FilamentHydro hydro)
{
  PetscFunctionBeginUser;
  f->hydro = hydro;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentSetFromOptions(Filament f)
{
  PetscReal angle = f->init_angle * 180.0 / PETSC_PI;

  PetscFunctionBeginUser;
  PetscOptionsBegin(f->comm, NULL, "Filament model (units L = 1, 1/S = 1)", "Filament");
  PetscCall(OFOptionsInt("-N", "Number of beads (>= 3)", "FilamentSetBeads", f->N, &f->N, NULL));
  PetscCall(OFOptionsInt("-dim", "Space dimension: 2 (planar) or 3", "FilamentSetBeads", f->dim, &f->dim, NULL));
  PetscCall(OFOptionsReal("-mu", "Elastoviscous number 8 pi eta S L^4/B (> 0)", "FilamentSetParameters", f->mu, &f->mu,
                          NULL));
  PetscCall(OFOptionsReal("-sigma", "Forcing frequency omega/S (> 0); period T = 2 pi/sigma", "FilamentSetParameters",
                          f->sigma, &f->sigma, NULL));
  PetscCall(OFOptionsReal("-K", "Stretching stiffness H d^2/B (> 0)", "FilamentSetParameters", f->K, &f->K, NULL));
  PetscCall(OFOptionsReal("-d_over_a", "Bead diameter over bond length, in (0, 4]", "FilamentSetParameters",
                          f->d_over_a, &f->d_over_a, NULL));
  PetscCall(OFOptionsEnum("-flow", "Background flow", "FilamentSetFlow", FilamentFlows, (PetscEnum)f->flow,
                          (PetscEnum *)&f->flow, NULL));
  PetscCall(OFOptionsEnum("-hydro",
                          "Hydrodynamic interactions: rpy (Rotne-Prager-Yamakawa) or local (self mobility only)",
                          "FilamentSetHydro", FilamentHydros, (PetscEnum)f->hydro, (PetscEnum *)&f->hydro, NULL));
  PetscCall(OFOptionsEnum("-mobility_type",
                          "Velocity backend: cpu, cuda (error if no GPU) or auto (the GPU when present and N is large "
                          "enough for it to be faster)",
                          "", FilamentMobilityTypes, (PetscEnum)f->mobtype, (PetscEnum *)&f->mobtype, NULL));
  PetscCall(OFOptionsReal("-init_angle", "Direction of the initial straight filament, degrees from x", "", angle,
                          &angle, NULL));
  PetscCall(OFOptionsReal("-init_perturb",
                          "Amplitude A (units of L) of the perpendicular displacement A sin(k pi i/(N-1))", "",
                          f->init_perturb, &f->init_perturb, NULL));
  PetscCall(OFOptionsInt("-init_perturb_mode", "Mode k (>= 1) of the initial perturbation", "", f->init_perturb_mode,
                         &f->init_perturb_mode, NULL));
  PetscCall(PetscOptionsBool("-paper_units",
                             "Also print the parameters in the paper's units (L = 1.28, S = 2, eta = 10, d = 0.005)",
                             "", f->paper_units, &f->paper_units, NULL));
  PetscOptionsEnd();
  f->init_angle = angle * PETSC_PI / 180.0;
  f->setup      = PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentSetUp(Filament f)
{
  PetscInt  n;
  PetscBool have;

  PetscFunctionBeginUser;
  if (f->setup) PetscFunctionReturn(0);
  PetscCheck(f->N >= 3 && f->N <= 100000, f->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-N %" PetscInt_FMT ": the number of beads must be in [3, 100000]", f->N);
  PetscCheck(f->dim == 2 || f->dim == 3, f->comm, PETSC_ERR_ARG_OUTOFRANGE, "-dim %" PetscInt_FMT ": must be 2 or 3",
             f->dim);
  PetscCheck(f->mu > 0 && PetscIsNormalReal(f->mu), f->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-mu %g: the elastoviscous number must be a finite number > 0", (double)f->mu);
  PetscCheck(f->sigma > 0 && PetscIsNormalReal(f->sigma), f->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-sigma %g: the frequency must be a finite number > 0", (double)f->sigma);
  PetscCheck(f->K > 0 && PetscIsNormalReal(f->K), f->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-K %g: the stretching stiffness must be a finite number > 0", (double)f->K);
  PetscCheck(f->d_over_a > 0 && f->d_over_a <= 4, f->comm, PETSC_ERR_ARG_OUTOFRANGE, "-d_over_a %g: must be in (0, 4]",
             (double)f->d_over_a);
  PetscCheck(f->init_perturb_mode >= 1, f->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-init_perturb_mode %" PetscInt_FMT ": must be >= 1", f->init_perturb_mode);
  PetscCheck(PetscIsNormalReal(f->init_perturb) || f->init_perturb == 0, f->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-init_perturb %g: must be finite", (double)f->init_perturb);
  f->a   = 1.0 / (f->N - 1);
  f->d   = f->d_over_a * f->a;
  f->B   = 1.0 / f->mu;
  f->H   = f->K * f->B / (f->d * f->d);
  f->mu0 = 8.0 / (3.0 * f->d); /* 1/(3 pi eta d) with 8 pi eta = 1 */
  n      = f->N * f->dim;
  PetscCall(PetscFree(f->F));
  PetscCall(PetscFree(f->dF));
  PetscCall(PetscFree(f->soa));
  PetscCall(PetscMalloc1(n, &f->F));
  PetscCall(PetscMalloc1(4 * f->N, &f->soa));
  /* the backend's and the device step's buffers were sized for an earlier N or dim */
  PetscCall(f->ops->destroy(f));
  PetscCall(FilamentCUDAStepDestroy(f));
  PetscCall(FilamentOpsCUDA.available(&have));
  f->ops = &FilamentOpsCPU;
  if (f->mobtype == FILAMENT_MOBILITY_CUDA) {
    PetscCheck(have, f->comm, PETSC_ERR_SUP,
               "-mobility_type cuda: no usable CUDA device (or this build has no CUDA backend); use -mobility_type cpu "
               "or auto");
    f->ops = &FilamentOpsCUDA;
  } else if (f->mobtype == FILAMENT_MOBILITY_AUTO && have && f->N >= FILAMENT_CUDA_AUTO_MIN_N)
    f->ops = &FilamentOpsCUDA;
  PetscCall(f->ops->setup(f));
  f->setup = PETSC_TRUE;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentView(Filament f, PetscViewer v)
{
  PetscFunctionBeginUser;
  PetscCall(PetscViewerASCIIPrintf(
      v, "Filament: N = %" PetscInt_FMT ", dim = %" PetscInt_FMT ", mu = %g, sigma = %g (T = %g), K = %g, d/a = %g\n",
      f->N, f->dim, (double)f->mu, (double)f->sigma, (double)(2 * PETSC_PI / f->sigma), (double)f->K,
      (double)f->d_over_a));
  {
    char why[128] = "";
    if (f->mobtype == FILAMENT_MOBILITY_AUTO) {
      PetscBool have;
      PetscCall(FilamentOpsCUDA.available(&have));
      if (!have)
        PetscCall(PetscSNPrintf(why, sizeof(why), " (auto: no GPU)"));
      else
        PetscCall(PetscSNPrintf(why, sizeof(why), " (auto: N %s %d, where the GPU is %s than this CPU)",
                                f->N >= FILAMENT_CUDA_AUTO_MIN_N ? ">=" : "<", FILAMENT_CUDA_AUTO_MIN_N,
                                f->ops == &FilamentOpsCUDA ? "faster" : "slower"));
    }
    PetscCall(PetscViewerASCIIPrintf(v, "  flow %s, hydrodynamics %s, velocity backend %s%s\n", FilamentFlows[f->flow],
                                     FilamentHydros[f->hydro], f->ops->name, why));
  }
  if (f->paper_units) {
    /* paper: L = 1.28, S = 2, eta = 10; B = 8 pi eta S L^4/mu, omega = sigma S, H = K B/d^2 with the paper's d */
    const PetscReal L = 1.28, S = 2.0, eta = 10.0, dp = f->d_over_a * L / (f->N - 1);
    const PetscReal B = 8 * PETSC_PI * eta * S * PetscPowReal(L, 4) / f->mu;
    PetscCall(PetscViewerASCIIPrintf(
        v, "  paper units: L = %g, S = %g, eta = %g, d = %g, B = %g, H = %g, omega = %g, T = %g\n", (double)L,
        (double)S, (double)eta, (double)dp, (double)B, (double)(f->K * B / (dp * dp)), (double)(f->sigma * S),
        (double)(2 * PETSC_PI / (f->sigma * S))));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentDestroy(Filament *fil)
{
  PetscFunctionBeginUser;
  if (!*fil) PetscFunctionReturn(0);
  PetscCall((*fil)->ops->destroy(*fil)); /* the velocity backend's contexts */
  PetscCall(FilamentCUDAStepDestroy(*fil)); /* the device step, where it exists */
  PetscCall(PetscFree((*fil)->F));
  PetscCall(PetscFree((*fil)->dF));
  PetscCall(PetscFree((*fil)->soa));
  PetscCall(PetscFree((*fil)->jvw));
  PetscCall(PetscFree(*fil));
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentGetBeads(Filament f, PetscInt *N, PetscInt *dim)
{
  PetscFunctionBeginUser;
  if (N) *N = f->N;
  if (dim) *dim = f->dim;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentGetStateSize(Filament f, PetscInt *n)
{
  PetscFunctionBeginUser;
  *n = f->N * f->dim;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentGetPeriod(Filament f, PetscReal *T)
{
  PetscFunctionBeginUser;
  *T = 2 * PETSC_PI / f->sigma;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentGetParameters(Filament f, PetscReal *mu, PetscReal *sigma, PetscReal *K, PetscReal *d_over_a)
{
  PetscFunctionBeginUser;
  if (mu) *mu = f->mu;
  if (sigma) *sigma = f->sigma;
  if (K) *K = f->K;
  if (d_over_a) *d_over_a = f->d_over_a;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentGetGeometry(Filament f, PetscReal *a, PetscReal *d)
{
  PetscFunctionBeginUser;
  if (a) *a = f->a;
  if (d) *d = f->d;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentGetFlow(Filament f, FilamentFlow *flow)
{
  PetscFunctionBeginUser;
  *flow = f->flow;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentGetHydro(Filament f, FilamentHydro *hydro)
{
  PetscFunctionBeginUser;
  *hydro = f->hydro;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentGetMu(Filament f, PetscReal *mu)
{
  PetscFunctionBeginUser;
  *mu = f->mu;
  PetscFunctionReturn(0);
}

/* either argument may be NULL */
PetscErrorCode FilamentGetInitPerturbation(Filament f, PetscReal *amplitude, PetscInt *mode)
{
  PetscFunctionBeginUser;
  if (amplitude) *amplitude = f->init_perturb;
  if (mode) *mode = f->init_perturb_mode;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentGetInitAngle(Filament f, PetscReal *angle)
{
  PetscFunctionBeginUser;
  *angle = f->init_angle;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentGetMobilityType(Filament f, FilamentMobilityType *t)
{
  PetscFunctionBeginUser;
  *t = f->ops->type;
  PetscFunctionReturn(0);
}

/* ---------------------------------------------------------------- elasticity */

static inline PetscReal Dot(PetscInt dim, const PetscReal *x, const PetscReal *y)
{
  PetscReal s = 0;
  for (PetscInt c = 0; c < dim; c++) s += x[c] * y[c];
  return s;
}

PetscErrorCode FilamentEnergy(Filament f, const PetscReal R[], PetscReal *Eb, PetscReal *Es)
{
  const PetscInt N = f->N, dim = f->dim;
  PetscReal      eb = 0, es = 0, up[3] = {0, 0, 0}, u[3];

  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < N - 1; i++) {
    PetscReal b[3], l;
    for (PetscInt c = 0; c < dim; c++) b[c] = R[(i + 1) * dim + c] - R[i * dim + c];
    l = PetscSqrtReal(Dot(dim, b, b));
    for (PetscInt c = 0; c < dim; c++) u[c] = b[c] / l;
    es += (l - f->a) * (l - f->a);
    if (i > 0) eb += 1 - Dot(dim, u, up);
    for (PetscInt c = 0; c < dim; c++) up[c] = u[c];
  }
  if (Eb) *Eb = f->B / f->a * eb;
  if (Es) *Es = f->H / (2 * f->a) * es;
  PetscFunctionReturn(0);
}

/* Bond gradients g_i = dE/db_i; the forces are F_k = g_k - g_{k-1}. */
PetscErrorCode FilamentForces(Filament f, const PetscReal R[], PetscReal F[])
{
  const PetscInt  N = f->N, dim = f->dim;
  const PetscReal kb = f->B / f->a, ks = f->H / f->a;
  PetscReal       up[3] = {0, 0, 0}, lp = 1, gp[3] = {0, 0, 0};

  PetscFunctionBeginUser;
  for (PetscInt k = 0; k < N * dim; k++) F[k] = 0;
  for (PetscInt i = 0; i < N - 1; i++) {
    PetscReal b[3], u[3], g[3], l, s;
    for (PetscInt c = 0; c < dim; c++) b[c] = R[(i + 1) * dim + c] - R[i * dim + c];
    l = PetscSqrtReal(Dot(dim, b, b));
    for (PetscInt c = 0; c < dim; c++) {
      u[c] = b[c] / l;
      g[c] = ks * (l - f->a) * u[c];
    }
    if (i > 0) {
      s = Dot(dim, u, up);
      for (PetscInt c = 0; c < dim; c++) {
        gp[c] += -kb * (u[c] - s * up[c]) / lp; /* bond i-1 */
        g[c] += -kb * (up[c] - s * u[c]) / l;   /* bond i */
      }
    }
    if (i > 0) /* bond i-1 is complete: it pulls bead i-1 by +g and bead i by -g */
      for (PetscInt c = 0; c < dim; c++) {
        F[i * dim + c] -= gp[c];
        F[(i - 1) * dim + c] += gp[c];
      }
    for (PetscInt c = 0; c < dim; c++) {
      gp[c] = g[c];
      up[c] = u[c];
    }
    lp = l;
  }
  for (PetscInt c = 0; c < dim; c++) {
    F[(N - 1) * dim + c] -= gp[c];
    F[(N - 2) * dim + c] += gp[c];
  }
  PetscFunctionReturn(0);
}

/* The force Jacobian is banded: bead j couples to beads j-2..j+2. Band storage: block (j, k = j + o - 2) of
   dF/dR at band[(5 j + o) 9 + 3 r + c], r, c < 3. */
static inline void AddBandBlock(PetscInt N, PetscReal *band, PetscInt bj, PetscInt bk, PetscReal s,
                                const PetscReal X[9])
{
  PetscReal *blk;
  if (bj < 0 || bk < 0 || bj >= N || bk >= N) return;
  blk = &band[(5 * bj + bk - bj + 2) * 9];
  for (PetscInt q = 0; q < 9; q++) blk[q] += s * X[q];
}

/* Bond-space Hessian block Y placed in bead space: b_i = R_{i+1} - R_i, so d2E/dR2 = D^T Hb D. */
static inline void AddBondBlock(PetscInt N, PetscReal *band, PetscInt i, PetscInt j, PetscReal s, const PetscReal Y[9])
{
  AddBandBlock(N, band, i + 1, j + 1, s, Y);
  AddBandBlock(N, band, i + 1, j, -s, Y);
  AddBandBlock(N, band, i, j + 1, -s, Y);
  AddBandBlock(N, band, i, j, s, Y);
}

/* dF/dR = -Hess(H), analytic, in band storage (N x 5 blocks of 3 x 3). For the pair (p = b_{i-1}, q = b_i),
   with P_u = I - u u^T, t = P_u w, s = u.w: d2E/dp2 = kb/lp^2 (u t^T + t u^T + s P_u),
   d2E/dpdq = -kb/(lp lq) P_u P_w; stretching: ks (u u^T + (l-a)/l P_u). */
PetscErrorCode FilamentForceJacobianBand(Filament f, const PetscReal R[], PetscReal band[])
{
  const PetscInt  N = f->N, dim = f->dim;
  const PetscReal kb = f->B / f->a, ks = f->H / f->a;
  PetscReal      *u, *l;

  PetscFunctionBeginUser;
  PetscCall(PetscMalloc2((N - 1) * 3, &u, N - 1, &l));
  PetscCall(PetscArrayzero(band, N * 5 * 9));
  for (PetscInt i = 0; i < N - 1; i++) {
    PetscReal b[3] = {0, 0, 0};
    for (PetscInt c = 0; c < dim; c++) b[c] = R[(i + 1) * dim + c] - R[i * dim + c];
    l[i] = PetscSqrtReal(Dot(dim, b, b));
    for (PetscInt c = 0; c < 3; c++) u[3 * i + c] = b[c] / l[i];
  }
  for (PetscInt i = 0; i < N - 1; i++) { /* stretching */
    const PetscReal *ui = &u[3 * i], fac = (l[i] - f->a) / l[i];
    PetscReal        Y[9];
    for (PetscInt r = 0; r < 3; r++)
      for (PetscInt c = 0; c < 3; c++) Y[r * 3 + c] = ks * (ui[r] * ui[c] + fac * ((r == c) - ui[r] * ui[c]));
    AddBondBlock(N, band, i, i, -1.0, Y);
  }
  for (PetscInt i = 1; i < N - 1; i++) { /* bending pair (i-1, i) */
    const PetscReal *up = &u[3 * (i - 1)], *uq = &u[3 * i];
    const PetscReal  lp = l[i - 1], lq = l[i], s = Dot(3, up, uq);
    PetscReal        Pp[9], Pq[9], tp[3], tq[3], Ypp[9], Yqq[9], Ypq[9], Yqp[9];
    for (PetscInt r = 0; r < 3; r++) {
      for (PetscInt c = 0; c < 3; c++) {
        Pp[r * 3 + c] = (r == c) - up[r] * up[c];
        Pq[r * 3 + c] = (r == c) - uq[r] * uq[c];
      }
    }
    for (PetscInt r = 0; r < 3; r++) {
      tp[r] = uq[r] - s * up[r];
      tq[r] = up[r] - s * uq[r];
    }
    for (PetscInt r = 0; r < 3; r++)
      for (PetscInt c = 0; c < 3; c++) {
        PetscReal pq = 0;
        for (PetscInt k = 0; k < 3; k++) pq += Pp[r * 3 + k] * Pq[k * 3 + c];
        Ypp[r * 3 + c] = kb / (lp * lp) * (up[r] * tp[c] + tp[r] * up[c] + s * Pp[r * 3 + c]);
        Yqq[r * 3 + c] = kb / (lq * lq) * (uq[r] * tq[c] + tq[r] * uq[c] + s * Pq[r * 3 + c]);
        Ypq[r * 3 + c] = -kb / (lp * lq) * pq;
      }
    for (PetscInt r = 0; r < 3; r++)
      for (PetscInt c = 0; c < 3; c++) Yqp[r * 3 + c] = Ypq[c * 3 + r];
    AddBondBlock(N, band, i - 1, i - 1, -1.0, Ypp);
    AddBondBlock(N, band, i, i, -1.0, Yqq);
    AddBondBlock(N, band, i - 1, i, -1.0, Ypq);
    AddBondBlock(N, band, i, i - 1, -1.0, Yqp);
  }
  PetscCall(PetscFree2(u, l));
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentForceJacobian(Filament f, const PetscReal R[], PetscReal dF[])
{
  const PetscInt N = f->N, dim = f->dim, n = N * dim;
  PetscReal     *band;

  PetscFunctionBeginUser;
  PetscCall(PetscMalloc1(N * 5 * 9, &band));
  PetscCall(FilamentForceJacobianBand(f, R, band));
  PetscCall(PetscArrayzero(dF, n * n));
  for (PetscInt j = 0; j < N; j++)
    for (PetscInt k = PetscMax(0, j - 2); k <= PetscMin(N - 1, j + 2); k++)
      for (PetscInt r = 0; r < dim; r++)
        for (PetscInt c = 0; c < dim; c++)
          dF[(j * dim + r) * n + k * dim + c] = band[(5 * j + k - j + 2) * 9 + r * 3 + c];
  PetscCall(PetscFree(band));
  PetscFunctionReturn(0);
}

/* ---------------------------------------------------------------- mobility */

/* RPY pair tensor M = A I + C r r^T (8 pi eta = 1) and the radial derivatives A', C' used by the Jacobian.
   Overlap branch (R < d) from Rotne-Prager-Yamakawa keeps M positive definite for compressed chains; R = 0 (i = j, or
   coincident beads) gives the self block A = mu0, C = A' = C' = 0. Both branches are computed and one is selected, with
   no control flow, so that the pair loops that inline this vectorize (-fno-trapping-math, CMakeLists.txt); iR returns
   1/R (1/d at R = 0, where every term it multiplies vanishes). */
static inline __attribute__((always_inline)) void RPYCoefficients(PetscReal R, PetscReal d, PetscReal mu0, PetscReal *A,
                                                                  PetscReal *C, PetscReal *dA, PetscReal *dC,
                                                                  PetscReal *iRout)
{
  const PetscInt  zero = R == 0, far = R >= d;
  const PetscReal d2 = d * d, nA = -mu0 * 9 / (16 * d), nC = mu0 * 3 / (16 * d);
  const PetscReal iR = 1 / (zero ? d : R), iR2 = iR * iR, iR3 = iR2 * iR, iR4 = iR2 * iR2;
  *A     = zero ? mu0 : far ? iR + d2 * iR3 / 6 : mu0 + nA * R;
  *C     = zero ? 0 : far ? iR3 - 0.5 * d2 * iR4 * iR : nC * iR;
  *dA    = zero ? 0 : far ? -iR2 - 0.5 * d2 * iR4 : nA;
  *dC    = zero ? 0 : far ? -3 * iR4 + 2.5 * d2 * iR4 * iR2 : -nC * iR2;
  *iRout = iR;
}

/* The planar RPY product U = M F, written to vectorize (as JacobianColumns2()): every ordered pair, bead i against
   all beads j with the sum over j in one reduction, the overlap branch as a select, and the zero separation (j = i, or
   coincident beads) giving A = mu0, C = 0, i.e. the self term mu0 F_i, without a test. Twice the pair evaluations of
   the symmetric loop below, in SIMD lanes. x, y, fx, fy: positions and forces as separate arrays. Compiled twice
   (target_clones, as JacobianColumns2()): on the 2-core VM's Zen 4 the AVX-512 clone takes the N = 256 right-hand
   side from 0.162 to 0.066 ms (bench_rhs_jacobian, bench/RESULTS.md). */
__attribute__((target_clones("arch=x86-64-v4", "default"))) static void
MobilityApply2(PetscInt N, const PetscReal *restrict x, const PetscReal *restrict y, const PetscReal *restrict fx,
               const PetscReal *restrict fy, PetscReal d, PetscReal mu0, PetscReal *restrict U)
{
  for (PetscInt i = 0; i < N; i++) {
    const PetscReal xi = x[i], yi = y[i];
    PetscReal       ux = 0, uy = 0;
    for (PetscInt j = 0; j < N; j++) {
      const PetscReal rx = xi - x[j], ry = yi - y[j];
      PetscReal       A, C, dA, dC, iR, rF;
      RPYCoefficients(PetscSqrtReal(rx * rx + ry * ry), d, mu0, &A, &C, &dA, &dC, &iR);
      rF = C * (rx * fx[j] + ry * fy[j]);
      ux += A * fx[j] + rF * rx;
      uy += A * fy[j] + rF * ry;
    }
    U[2 * i]     = ux;
    U[2 * i + 1] = uy;
  }
}

/* U = M F; each pair is visited once and applied both ways (M_ij = M_ji), halving the work (planar RPY:
   MobilityApply2()). */
PetscErrorCode FilamentMobilityApply(Filament f, const PetscReal R[], const PetscReal F[], PetscReal U[])
{
  const PetscInt N = f->N, dim = f->dim;

  PetscFunctionBeginUser;
  if (dim == 2 && f->hydro == FILAMENT_HYDRO_RPY) {
    PetscReal *w = f->soa;
    for (PetscInt i = 0; i < N; i++)
      w[i] = R[2 * i], w[N + i] = R[2 * i + 1], w[2 * N + i] = F[2 * i], w[3 * N + i] = F[2 * i + 1];
    MobilityApply2(N, w, w + N, w + 2 * N, w + 3 * N, f->d, f->mu0, U);
    PetscFunctionReturn(0);
  }
  for (PetscInt k = 0; k < N * dim; k++) U[k] = f->mu0 * F[k];
  if (f->hydro == FILAMENT_HYDRO_LOCAL) PetscFunctionReturn(0);
  for (PetscInt i = 0; i < N; i++) {
    const PetscReal *Ri = &R[i * dim], *Fi = &F[i * dim];
    PetscReal        Ui[3] = {0, 0, 0};
    for (PetscInt j = i + 1; j < N; j++) {
      const PetscReal *Rj = &R[j * dim], *Fj = &F[j * dim];
      PetscReal        r[3] = {0, 0, 0}, A, C, dA, dC, iR, rFj, rFi;
      for (PetscInt c = 0; c < dim; c++) r[c] = Ri[c] - Rj[c];
      RPYCoefficients(PetscSqrtReal(Dot(dim, r, r)), f->d, f->mu0, &A, &C, &dA, &dC, &iR);
      rFj = Dot(dim, r, Fj);
      rFi = Dot(dim, r, Fi);
      for (PetscInt c = 0; c < dim; c++) {
        Ui[c] += A * Fj[c] + C * rFj * r[c];
        U[j * dim + c] += A * Fi[c] + C * rFi * r[c];
      }
    }
    for (PetscInt c = 0; c < dim; c++) U[i * dim + c] += Ui[c];
  }
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentMobilityMatrix(Filament f, const PetscReal R[], PetscReal M[])
{
  const PetscInt N = f->N, dim = f->dim, n = N * dim;

  PetscFunctionBeginUser;
  PetscCall(PetscArrayzero(M, n * n));
  for (PetscInt i = 0; i < N; i++) {
    for (PetscInt c = 0; c < dim; c++) M[(i * dim + c) * n + i * dim + c] = f->mu0;
    if (f->hydro == FILAMENT_HYDRO_LOCAL) continue;
    for (PetscInt j = 0; j < N; j++) {
      PetscReal r[3] = {0, 0, 0}, A, C, dA, dC, iR;
      if (j == i) continue;
      for (PetscInt c = 0; c < dim; c++) r[c] = R[i * dim + c] - R[j * dim + c];
      RPYCoefficients(PetscSqrtReal(Dot(dim, r, r)), f->d, f->mu0, &A, &C, &dA, &dC, &iR);
      for (PetscInt a = 0; a < dim; a++)
        for (PetscInt b = 0; b < dim; b++) M[(i * dim + a) * n + j * dim + b] = A * (a == b) + C * r[a] * r[b];
    }
  }
  PetscFunctionReturn(0);
}

/* ---------------------------------------------------------------- flow */

PetscErrorCode FilamentFlowGradient(Filament f, PetscReal t, PetscReal G[9])
{
  PetscFunctionBeginUser;
  for (PetscInt k = 0; k < 9; k++) G[k] = 0;
  switch (f->flow) {
  case FILAMENT_FLOW_PERIODIC:
    G[1] = PetscSinReal(f->sigma * t); /* u_x = sin(sigma t) y */
    break;
  case FILAMENT_FLOW_STEADY:
    G[1] = 1;
    break;
  case FILAMENT_FLOW_EXTENSION: /* compression along x, extension along y: e(-x, y) */
    G[0] = -1;
    G[4] = 1;
    break;
  case FILAMENT_FLOW_NONE:
    break;
  }
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentFlowGradientRate(Filament f, PetscReal t, PetscReal dG[9])
{
  PetscFunctionBeginUser;
  for (PetscInt k = 0; k < 9; k++) dG[k] = 0;
  if (f->flow == FILAMENT_FLOW_PERIODIC) dG[1] = f->sigma * PetscCosReal(f->sigma * t);
  PetscFunctionReturn(0);
}

/* ---------------------------------------------------------------- velocity */

/* The flow gradient in axes turned by theta against the lab's, Q^T G Q with Q the rotation by theta in the plane
   (the co-rotating frame of the Integrator, -integ_frame corotating); theta = 0 gives G itself, bitwise. With dGdt and
   dGdtheta (either may be NULL): its derivatives in t (Q^T (dG/dt) Q) and in theta (Ghat E - E Ghat, E = dQ/dtheta at
   0). */
PetscErrorCode FilamentFlowGradientInFrame(Filament f, PetscReal t, PetscReal theta, PetscReal G[9], PetscReal dGdt[9],
                                           PetscReal dGdtheta[9])
{
  PetscReal G0[9], R0[9];

  PetscFunctionBeginUser;
  PetscCall(FilamentFlowGradient(f, t, G0));
  PetscCall(FilamentFlowGradientRate(f, t, R0));
  if (theta == 0) {
    PetscCall(PetscArraycpy(G, G0, 9));
    if (dGdt) PetscCall(PetscArraycpy(dGdt, R0, 9));
  } else {
    PetscCheck(f->dim == 2, f->comm, PETSC_ERR_SUP, "the co-rotating frame is planar (-dim 2)");
    const PetscReal c = PetscCosReal(theta), s = PetscSinReal(theta), Q[4] = {c, -s, s, c};
    for (PetscInt w = 0; w < 2; w++) {
      const PetscReal *A = w ? R0 : G0;
      PetscReal       *B = w ? dGdt : G;
      if (!B) continue;
      for (PetscInt k = 0; k < 9; k++) B[k] = 0;
      for (PetscInt a = 0; a < 2; a++) /* B_ab = sum_cd Q_ca A_cd Q_db */
        for (PetscInt b = 0; b < 2; b++) {
          PetscReal sum = 0;
          for (PetscInt cc = 0; cc < 2; cc++)
            for (PetscInt d = 0; d < 2; d++) sum += Q[cc * 2 + a] * A[cc * 3 + d] * Q[d * 2 + b];
          B[a * 3 + b] = sum;
        }
    }
  }
  if (dGdtheta) { /* Ghat E - E Ghat, E = [0 -1; 1 0] */
    for (PetscInt k = 0; k < 9; k++) dGdtheta[k] = 0;
    dGdtheta[0] = G[1] + G[3];
    dGdtheta[1] = -G[0] + G[4];
    dGdtheta[3] = G[4] - G[0];
    dGdtheta[4] = -G[3] - G[1];
  }
  PetscFunctionReturn(0);
}

static PetscErrorCode FilamentVelocityCPU(Filament f, const PetscReal G[9], const PetscReal R[], PetscReal V[])
{
  const PetscInt N = f->N, dim = f->dim;

  PetscFunctionBeginUser;
  PetscCall(FilamentForces(f, R, f->F));
  PetscCall(FilamentMobilityApply(f, R, f->F, V));
  for (PetscInt i = 0; i < N; i++)
    for (PetscInt a = 0; a < dim; a++)
      for (PetscInt b = 0; b < dim; b++) V[i * dim + a] += G[a * 3 + b] * R[i * dim + b];
  PetscFunctionReturn(0);
}

/* V of the positions R given in axes turned by theta (in those axes): the elastic and hydrodynamic parts do not
   depend on the axes, the flow's gradient is Q^T G Q. On the CPU only (the device kernels take the lab's flow). */
PetscErrorCode FilamentVelocityInFrame(Filament f, PetscReal t, PetscReal theta, const PetscReal R[], PetscReal V[])
{
  PetscReal G[9];

  PetscFunctionBeginUser;
  PetscCheck(f->ops->type == FILAMENT_MOBILITY_CPU, f->comm, PETSC_ERR_SUP,
             "the velocity in a turned frame (-integ_frame corotating) runs on the CPU: use -mobility_type cpu");
  PetscCall(FilamentFlowGradientInFrame(f, t, theta, G, NULL, NULL));
  PetscCall(FilamentVelocityCPU(f, G, R, V));
  PetscFunctionReturn(0);
}

/* The CPU backend: no contexts of its own (the work space is the filament's), one filament after another */
static PetscErrorCode AvailableCPU(PetscBool *avail)
{
  PetscFunctionBeginUser;
  *avail = PETSC_TRUE;
  PetscFunctionReturn(0);
}

static PetscErrorCode NothingCPU(Filament f)
{
  PetscFunctionBeginUser;
  (void)f;
  PetscFunctionReturn(0);
}

static PetscErrorCode VelocityBatchCPU(Filament f, PetscInt nb, PetscReal t, const PetscReal R[], PetscReal V[])
{
  const PetscInt n = f->N * f->dim;
  PetscReal      G[9];

  PetscFunctionBeginUser;
  PetscCall(FilamentFlowGradient(f, t, G));
  for (PetscInt b = 0; b < nb; b++) PetscCall(FilamentVelocityCPU(f, G, &R[b * n], &V[b * n]));
  PetscFunctionReturn(0);
}

static PetscErrorCode VelocityEnsembleCPU(PetscInt nb, const Filament fil[], PetscReal t, const PetscReal R[],
                                          PetscReal V[])
{
  const PetscInt n = fil[0]->N * fil[0]->dim;
  PetscReal      G[9];

  PetscFunctionBeginUser;
  PetscCall(FilamentFlowGradient(fil[0], t, G)); /* the members share the flow (FilamentEnsembleCompatible) */
  for (PetscInt b = 0; b < nb; b++) PetscCall(FilamentVelocityCPU(fil[b], G, &R[b * n], &V[b * n]));
  PetscFunctionReturn(0);
}

static const FilamentOps FilamentOpsCPU = {FILAMENT_MOBILITY_CPU, "cpu", AvailableCPU, NothingCPU, NothingCPU,
                                           VelocityBatchCPU, VelocityEnsembleCPU};

PetscErrorCode FilamentVelocityBatch(Filament f, PetscInt nb, PetscReal t, const PetscReal R[], PetscReal V[])
{
  PetscFunctionBeginUser;
  PetscCall(f->ops->velocitybatch(f, nb, t, R, V));
  PetscFunctionReturn(0);
}

/* Everything but mu (B, H) must agree: the device launch shares N, dim, geometry, mobility and the flow; K may
   differ too, since it enters only through H. */
PetscErrorCode FilamentEnsembleCompatible(PetscInt nb, const Filament fil[], PetscBool *ok, char why[], size_t len)
{
  PetscFunctionBeginUser;
  *ok = PETSC_TRUE;
  if (why && len) why[0] = 0;
  for (PetscInt b = 0; b < nb; b++) {
    const Filament f = fil[b], g = fil[0];
    const char    *what = NULL;
    PetscCall(FilamentSetUp(f));
    if (f->N != g->N || f->dim != g->dim) what = "N or dim";
    else if (f->flow != g->flow || f->sigma != g->sigma) what = "the flow or sigma";
    else if (f->hydro != g->hydro || f->a != g->a || f->d != g->d || f->mu0 != g->mu0)
      what = "the hydrodynamics (-hydro, -d_over_a)";
    else if (f->ops != g->ops) what = "the backend (-mobility_type)";
    if (what) {
      *ok = PETSC_FALSE;
      if (why) PetscCall(PetscSNPrintf(why, len, "member %" PetscInt_FMT " differs from member 0 in %s", b, what));
      break;
    }
  }
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentVelocityEnsemble(PetscInt nb, const Filament fil[], PetscReal t, const PetscReal R[],
                                        PetscReal V[])
{
  PetscFunctionBeginUser;
  PetscCall(fil[0]->ops->velocityensemble(nb, fil, t, R, V)); /* the members share it (FilamentEnsembleCompatible) */
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentVelocity(Filament f, PetscReal t, const PetscReal R[], PetscReal V[])
{
  PetscFunctionBeginUser;
  PetscCall(FilamentVelocityBatch(f, 1, t, R, V));
  PetscFunctionReturn(0);
}

/* J = dV/dR = M dF/dR + (dM/dR) F + G, dense, column-major with leading dimension ld (the layout of PETSc's
   MATSEQDENSE and LAPACK). M is symmetric, so its columns are contiguous rows and a column of M dF is a
   combination of the <= 10 columns of M that the banded dF/dR selects. The second term: for the pair (i, j),
   Q = d(M(r) F_j)/dr with r = R_i - R_j is A' F rhat^T + C' (r.F) r rhat^T + C (r F^T + (r.F) I); it enters
   J_ii (+Q) and J_ij (-Q). */
/* The pair part of FilamentVelocityJacobian(): for i < j, M_ij = M_ji = A I + C r r^T (r = R_i - R_j) into the
   n x n M, and -(dM/dR) F of both directions into the column-major J with their sums in the diagonal blocks D.
   Inlined with a constant dim so that the small loops unroll (used for dim 3; dim 2 has JacobianColumns2()). Half of
   the writes are strided by a column: the pairs go in tiles of 32 x 32 beads so that the rows and columns they touch
   stay in cache. */
static inline __attribute__((always_inline)) void
JacobianPairs(const PetscInt dim, PetscInt N, const PetscReal *restrict R, const PetscReal *restrict F, PetscReal d,
              PetscReal mu0, PetscInt ld, PetscReal *restrict M, PetscReal *restrict J, PetscReal *restrict D)
{
  const PetscInt n = N * dim, T = 32;

  for (PetscInt ib = 0; ib < N; ib += T)
    for (PetscInt jb = ib; jb < N; jb += T)
      for (PetscInt i = ib; i < PetscMin(ib + T, N); i++) {
        const PetscReal *Fi = &F[i * dim];
        PetscReal        Di[9] = {0};
        for (PetscInt j = PetscMax(i + 1, jb); j < PetscMin(jb + T, N); j++) {
          const PetscReal *Fj   = &F[j * dim];
          PetscReal        r[3] = {0, 0, 0}, iRn, A, C, dA, dC, rFj = 0, rFi = 0;
          for (PetscInt c = 0; c < dim; c++) {
            r[c] = R[i * dim + c] - R[j * dim + c];
            rFj += r[c] * Fj[c];
            rFi += r[c] * Fi[c];
          }
          RPYCoefficients(PetscSqrtReal(Dot(dim, r, r)), d, mu0, &A, &C, &dA, &dC, &iRn);
          for (PetscInt a = 0; a < dim; a++)
            for (PetscInt b = 0; b < dim; b++)
              M[(i * dim + a) * n + j * dim + b] = M[(j * dim + b) * n + i * dim + a] = A * (a == b) + C * r[a] * r[b];
          for (PetscInt a = 0; a < dim; a++)
            for (PetscInt b = 0; b < dim; b++) {
              /* velocity of i from the force on j (separation r), and of j from the force on i (separation -r) */
              const PetscReal Qij = (dA * Fj[a] + dC * rFj * r[a]) * r[b] * iRn + C * (r[a] * Fj[b] + rFj * (a == b));
              const PetscReal Qji = -(dA * Fi[a] + dC * rFi * r[a]) * r[b] * iRn - C * (r[a] * Fi[b] + rFi * (a == b));
              J[(j * dim + b) * ld + i * dim + a] -= Qij;
              Di[a * 3 + b] += Qij;
              J[(i * dim + b) * ld + j * dim + a] -= Qji;
              D[j * 9 + a * 3 + b] += Qji;
            }
        }
        for (PetscInt k = 0; k < 9; k++) D[i * 9 + k] += Di[k];
      }
}

/* The planar RPY case of FilamentVelocityJacobian() (the one the headline runs), written to vectorize: the pairs are
   visited as ordered pairs, one column bead j at a time against every bead i, so that each write (the columns of M
   and J that belong to bead j, the diagonal sums D of bead i) is contiguous in i, the overlap branch is a select, and
   a zero separation (i = j, or coincident beads) gives A = mu0, C = A' = C' = 0, i.e. the self block of M and no
   (dM/dR) F term, without a test in the loop. Twice the pair evaluations of JacobianPairs(), in SIMD lanes (the whole
   Jacobian is 1.4x faster at N = 256, bench_rhs_jacobian). Every entry of M and of J's first n rows is written, so
   neither needs zeroing; M stays exactly symmetric (R_i - R_j = -(R_j - R_i) in floating point). Compiled twice
   (target_clones), for AVX-512 (x86-64-v4) and for the build's baseline, the loader picking by the CPU: the same
   operations in the same order per entry and no FMA contraction, so both give bitwise the same J; with BandColumn10()
   the AVX-512 versions take the Jacobian from 0.77 to 0.31 ms at N = 256 (bench_rhs_jacobian, the 2-core AMD EPYC VM).
 */
__attribute__((target_clones("arch=x86-64-v4", "default"))) static void
JacobianColumns2(PetscInt  N, const PetscReal *restrict x, const PetscReal *restrict y, const PetscReal *restrict F,
                 PetscReal d, PetscReal mu0, PetscInt ld, PetscReal *restrict M, PetscReal *restrict J,
                 PetscReal *restrict D)
{
  const PetscInt n = 2 * N;

  for (PetscInt k = 0; k < 4 * N; k++) D[k] = 0;
  for (PetscInt j = 0; j < N; j++) {
    const PetscReal xj = x[j], yj = y[j], Fx = F[2 * j], Fy = F[2 * j + 1];
    PetscReal *restrict M0 = &M[2 * j * n], *restrict M1 = &M[(2 * j + 1) * n];
    PetscReal *restrict J0 = &J[2 * j * ld], *restrict J1 = &J[(2 * j + 1) * ld];
    for (PetscInt i = 0; i < N; i++) {
      const PetscReal rx = x[i] - xj, ry = y[i] - yj;
      PetscReal       A, C, dA, dC, iR;
      RPYCoefficients(PetscSqrtReal(rx * rx + ry * ry), d, mu0, &A, &C, &dA, &dC, &iR);
      const PetscReal rF = rx * Fx + ry * Fy, g0 = (dA * Fx + dC * rF * rx) * iR, g1 = (dA * Fy + dC * rF * ry) * iR;
      /* Q(a, b) = d(M(r) F_j)_a / dr_b: velocity of bead i from the force on bead j */
      const PetscReal Q00 = g0 * rx + C * (rx * Fx + rF), Q01 = g0 * ry + C * rx * Fy;
      const PetscReal Q10 = g1 * rx + C * ry * Fx, Q11 = g1 * ry + C * (ry * Fy + rF);
      M0[2 * i]     = A + C * rx * rx;
      M0[2 * i + 1] = C * ry * rx;
      M1[2 * i]     = C * rx * ry;
      M1[2 * i + 1] = A + C * ry * ry;
      J0[2 * i]     = -Q00;
      J0[2 * i + 1] = -Q10;
      J1[2 * i]     = -Q01;
      J1[2 * i + 1] = -Q11;
      D[i] += Q00;
      D[N + i] += Q01;
      D[2 * N + i] += Q10;
      D[3 * N + i] += Q11;
    }
  }
}

/* c += sum_l w_l m_l over the 10 columns m_l of M that the planar band of an interior bead selects (a column of
   M dF/dR), in one pass; compiled twice as JacobianColumns2(). */
__attribute__((target_clones("arch=x86-64-v4", "default"))) static void
BandColumn10(PetscInt n, const PetscReal *const Mc[], const PetscReal w[], PetscReal *restrict c)
{
  const PetscReal *restrict m0 = Mc[0], *restrict m1 = Mc[1], *restrict m2 = Mc[2], *restrict m3 = Mc[3],
                            *restrict m4 = Mc[4];
  const PetscReal *restrict m5 = Mc[5], *restrict m6 = Mc[6], *restrict m7 = Mc[7], *restrict m8 = Mc[8],
                            *restrict m9 = Mc[9];
  const PetscReal w0 = w[0], w1 = w[1], w2 = w[2], w3 = w[3], w4 = w[4], w5 = w[5], w6 = w[6], w7 = w[7], w8 = w[8],
                  w9 = w[9];

  for (PetscInt q = 0; q < n; q++)
    c[q] = c[q] + w0 * m0[q] + w1 * m1[q] + w2 * m2[q] + w3 * m3[q] + w4 * m4[q] + w5 * m5[q] + w6 * m6[q] +
           w7 * m7[q] + w8 * m8[q] + w9 * m9[q];
}

static PetscErrorCode VelocityJacobian(Filament f, const PetscReal G[9], const PetscReal R[], PetscInt ld,
                                       PetscReal J[])
{
  const PetscInt  N = f->N, dim = f->dim, n = N * dim;
  const PetscBool planar = (PetscBool)(dim == 2 && f->hydro == FILAMENT_HYDRO_RPY);
  PetscReal       *M, *F = f->F, *band, *D;

  PetscFunctionBeginUser;
  if (!f->dF) PetscCall(PetscMalloc1(n * n, &f->dF));
  M = f->dF;
  PetscCall(PetscMalloc2(N * 5 * 9, &band, N * 9, &D));
  PetscCall(FilamentForces(f, R, F));
  PetscCall(FilamentForceJacobianBand(f, R, band));
  if (planar) {
    /* positions as separate x and y arrays, so that the inner loop loads them contiguously; D holds 2 x 2 blocks */
    PetscReal *xy = f->soa;
    for (PetscInt i = 0; i < N; i++) xy[i] = R[2 * i], xy[N + i] = R[2 * i + 1];
    JacobianColumns2(N, xy, xy + N, F, f->d, f->mu0, ld, M, J, D);
  } else {
    PetscCall(PetscArrayzero(D, N * 9));
    PetscCall(PetscArrayzero(M, n * n));
    for (PetscInt k = 0; k < n; k++) PetscCall(PetscArrayzero(&J[k * ld], n));
    for (PetscInt i = 0; i < N; i++)
      for (PetscInt c = 0; c < dim; c++) M[(i * dim + c) * n + i * dim + c] = f->mu0;
    /* One pass over the unordered pairs (one square root and one set of RPY coefficients each): the symmetric
       mobility blocks M_ij = M_ji, and the terms (dM/dR) F of both directions, into J and its diagonal blocks D. */
    if (f->hydro == FILAMENT_HYDRO_RPY) JacobianPairs(3, N, R, F, f->d, f->mu0, ld, M, J, D);
  }
  /* M (dF/dR): dF/dR is banded (bending couples beads k-2..k+2), so the dim columns of bead k in J are combinations of
     the <= 5 dim columns of M of beads k-2..k+2 (M is symmetric: its columns are its rows, contiguous) */
  for (PetscInt k = 0; k < N; k++) {
    const PetscReal *Mc[15];
    PetscReal        w[15][3];
    PetscInt         nc = 0;
    for (PetscInt j = PetscMax(0, k - 2); j <= PetscMin(N - 1, k + 2); j++)
      for (PetscInt c = 0; c < dim; c++, nc++) {
        Mc[nc] = &M[(j * dim + c) * n];
        for (PetscInt b = 0; b < dim; b++) w[nc][b] = band[(5 * j + k - j + 2) * 9 + c * 3 + b];
      }
    if (dim == 2 &&
        nc == 10) /* planar interior bead: each column in one pass, its sum in the order of the loop below */
      for (PetscInt b = 0; b < 2; b++) {
        PetscReal wb[10];
        for (PetscInt l = 0; l < 10; l++) wb[l] = w[l][b];
        BandColumn10(n, Mc, wb, &J[(2 * k + b) * ld]);
      }
    else
      for (PetscInt b = 0; b < dim; b++) {
        PetscReal *restrict col = &J[(k * dim + b) * ld];
        for (PetscInt l = 0; l < nc; l++) {
          const PetscReal wl = w[l][b], *restrict m = Mc[l];
          for (PetscInt q = 0; q < n; q++) col[q] += wl * m[q];
        }
      }
  }
  for (PetscInt i = 0; i < N; i++)
    for (PetscInt a = 0; a < dim; a++)
      for (PetscInt b = 0; b < dim; b++)
        J[(i * dim + b) * ld + i * dim + a] += (planar ? D[(a * 2 + b) * N + i] : D[i * 9 + a * 3 + b]) + G[a * 3 + b];
  PetscCall(PetscFree2(band, D));
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentVelocityJacobian(Filament f, PetscReal t, const PetscReal R[], PetscInt ld, PetscReal J[])
{
  PetscReal G[9];

  PetscFunctionBeginUser;
  PetscCall(FilamentFlowGradient(f, t, G));
  PetscCall(VelocityJacobian(f, G, R, ld, J));
  PetscFunctionReturn(0);
}

/* dV/dR of FilamentVelocityInFrame(), in the same axes */
PetscErrorCode FilamentVelocityJacobianInFrame(Filament f, PetscReal t, PetscReal theta, const PetscReal R[],
                                               PetscInt ld, PetscReal J[])
{
  PetscReal G[9];

  PetscFunctionBeginUser;
  PetscCall(FilamentFlowGradientInFrame(f, t, theta, G, NULL, NULL));
  PetscCall(VelocityJacobian(f, G, R, ld, J));
  PetscFunctionReturn(0);
}

/* The planar RPY part of the Jacobian's product for K directions at once (K a constant, so that the loop over
   directions unrolls): for each source bead j and every target bead i, with r = R_i - R_j, e = dR_i - dR_j and
   s = r.e / |r|,
     d(M(r) F_j) + M(r) dF_j = (A' s) F_j + A dF_j + (C' s (r.F_j) + C (e.F_j + r.dF_j)) r + C (r.F_j) e,
   the derivative of A F + C (r.F) r along e. The loop over i writes arrays indexed by i (no reduction), so it
   vectorizes as JacobianColumns2() does; the self pair (r = 0) gives A = mu0, C = A' = C' = 0, i.e. mu0 dF_i.
   x, y, fx, fy: positions and forces; ex, ey, gx, gy: direction q's dR and dF at [q N + i]; ux, uy: the result.
   The targets go in tiles of JACOBIAN_APPLY_TILE beads, so that a tile's ex, ey, ux, uy for 8 directions (16 KB)
   stay in the L1 cache while every source passes over them. */
#define JACOBIAN_APPLY_TILE 64
static inline __attribute__((always_inline)) void JacobianApplyPairs2(const PetscInt K, PetscInt N,
                                                                      const PetscReal *restrict x,
                                                                      const PetscReal *restrict y,
                                                                      const PetscReal *restrict fx,
                                                                      const PetscReal *restrict fy,
                                                                      const PetscReal *restrict ex,
                                                                      const PetscReal *restrict ey,
                                                                      const PetscReal *restrict gx,
                                                                      const PetscReal *restrict gy, PetscReal d,
                                                                      PetscReal mu0, PetscReal *restrict ux,
                                                                      PetscReal *restrict uy)
{
  for (PetscInt k = 0; k < K * N; k++) ux[k] = uy[k] = 0;
  for (PetscInt i0 = 0; i0 < N; i0 += JACOBIAN_APPLY_TILE)
  for (PetscInt j = 0; j < N; j++) {
    const PetscReal xj = x[j], yj = y[j], Fx = fx[j], Fy = fy[j];
    const PetscInt  i1 = PetscMin(N, i0 + JACOBIAN_APPLY_TILE);
    PetscReal       exj[K], eyj[K], gxj[K], gyj[K];
    for (PetscInt q = 0; q < K; q++) {
      exj[q] = ex[q * N + j], eyj[q] = ey[q * N + j];
      gxj[q] = gx[q * N + j], gyj[q] = gy[q * N + j];
    }
#pragma GCC ivdep
    for (PetscInt i = i0; i < i1; i++) {
      const PetscReal rx = x[i] - xj, ry = y[i] - yj;
      PetscReal       A, C, dA, dC, iR;
      RPYCoefficients(PetscSqrtReal(rx * rx + ry * ry), d, mu0, &A, &C, &dA, &dC, &iR);
      const PetscReal rF = rx * Fx + ry * Fy, CrF = C * rF;
#pragma GCC unroll 8
      for (PetscInt q = 0; q < K; q++) {
        const PetscReal erx = ex[q * N + i] - exj[q], ery = ey[q * N + i] - eyj[q];
        const PetscReal s = (rx * erx + ry * ery) * iR;
        const PetscReal w = dC * s * rF + C * (erx * Fx + ery * Fy + rx * gxj[q] + ry * gyj[q]);
        ux[q * N + i] += dA * s * Fx + A * gxj[q] + w * rx + CrF * erx;
        uy[q * N + i] += dA * s * Fy + A * gyj[q] + w * ry + CrF * ery;
      }
    }
  }
}

#define JACOBIAN_APPLY_PAIRS2(K) \
  __attribute__((target_clones("arch=x86-64-v4", "default"))) static void JacobianApplyPairs2_##K( \
    PetscInt N, const PetscReal *restrict x, const PetscReal *restrict y, const PetscReal *restrict fx, \
    const PetscReal *restrict fy, const PetscReal *restrict ex, const PetscReal *restrict ey, \
    const PetscReal *restrict gx, const PetscReal *restrict gy, PetscReal d, PetscReal mu0, PetscReal *restrict ux, \
    PetscReal *restrict uy) \
  { \
    JacobianApplyPairs2(K, N, x, y, fx, fy, ex, ey, gx, gy, d, mu0, ux, uy); \
  }
JACOBIAN_APPLY_PAIRS2(1)
JACOBIAN_APPLY_PAIRS2(2)
JACOBIAN_APPLY_PAIRS2(4)
JACOBIAN_APPLY_PAIRS2(8)

/* dF = (dF/dR) e with the band of FilamentForceJacobianBand() */
static void ForceBandApply(PetscInt N, PetscInt dim, const PetscReal band[], const PetscReal e[], PetscReal dF[])
{
  for (PetscInt j = 0; j < N; j++)
    for (PetscInt r = 0; r < dim; r++) {
      PetscReal v = 0;
      for (PetscInt k = PetscMax(0, j - 2); k <= PetscMin(N - 1, j + 2); k++)
        for (PetscInt c = 0; c < dim; c++) v += band[(5 * j + k - j + 2) * 9 + r * 3 + c] * e[k * dim + c];
      dF[j * dim + r] = v;
    }
}

/* dV = M (dF/dR) dR + (dM[dR]) F + G dR for k directions, without forming the Jacobian: one pass over the pairs for
   up to 8 directions (their RPY coefficients computed once), where the Jacobian costs a pass with n columns. */
static PetscErrorCode VelocityJacobianApply(Filament f, const PetscReal G[9], const PetscReal R[], PetscInt k,
                                            PetscInt ld, const PetscReal dR[], PetscReal dV[])
{
  const PetscInt  N = f->N, dim = f->dim, n = N * dim, KB = 8;
  const PetscBool planar = (PetscBool)(dim == 2 && f->hydro == FILAMENT_HYDRO_RPY);
  const PetscInt  need = N * 45 + (planar ? 6 * KB * N : n);
  PetscReal      *band, *F = f->F;

  PetscFunctionBeginUser;
  if (need > f->jvcap) {
    PetscCall(PetscFree(f->jvw));
    PetscCall(PetscMalloc1(need, &f->jvw));
    f->jvcap = need;
  }
  band = f->jvw;
  PetscCall(FilamentForces(f, R, F));
  PetscCall(FilamentForceJacobianBand(f, R, band));
  if (planar) {
    PetscReal *xy = f->soa, *w = f->jvw + N * 45;
    for (PetscInt i = 0; i < N; i++) {
      xy[i] = R[2 * i], xy[N + i] = R[2 * i + 1];
      xy[2 * N + i] = F[2 * i], xy[3 * N + i] = F[2 * i + 1];
    }
    for (PetscInt q0 = 0; q0 < k; q0 += KB) {
      const PetscInt nq = PetscMin(KB, k - q0), K = nq == 1 ? 1 : nq == 2 ? 2 : nq <= 4 ? 4 : 8;
      PetscReal     *ex = w, *ey = w + K * N, *gx = w + 2 * K * N, *gy = w + 3 * K * N;
      PetscReal     *ux = w + 4 * K * N, *uy = w + 5 * K * N;
      for (PetscInt q = 0; q < K; q++) {
        const PetscReal *e = &dR[(q0 + q) * ld];
        PetscReal       *g = ux; /* dF of this direction, bead-major, before the pair pass overwrites ux */
        if (q >= nq) {
          for (PetscInt i = 0; i < N; i++) ex[q * N + i] = ey[q * N + i] = gx[q * N + i] = gy[q * N + i] = 0;
          continue;
        }
        ForceBandApply(N, 2, band, e, g);
        for (PetscInt i = 0; i < N; i++) {
          ex[q * N + i] = e[2 * i], ey[q * N + i] = e[2 * i + 1];
          gx[q * N + i] = g[2 * i], gy[q * N + i] = g[2 * i + 1];
        }
      }
      switch (K) {
      case 1: JacobianApplyPairs2_1(N, xy, xy + N, xy + 2 * N, xy + 3 * N, ex, ey, gx, gy, f->d, f->mu0, ux, uy); break;
      case 2: JacobianApplyPairs2_2(N, xy, xy + N, xy + 2 * N, xy + 3 * N, ex, ey, gx, gy, f->d, f->mu0, ux, uy); break;
      case 4: JacobianApplyPairs2_4(N, xy, xy + N, xy + 2 * N, xy + 3 * N, ex, ey, gx, gy, f->d, f->mu0, ux, uy); break;
      default: JacobianApplyPairs2_8(N, xy, xy + N, xy + 2 * N, xy + 3 * N, ex, ey, gx, gy, f->d, f->mu0, ux, uy);
      }
      for (PetscInt q = 0; q < nq; q++) {
        const PetscReal *e = &dR[(q0 + q) * ld];
        PetscReal       *v = &dV[(q0 + q) * ld];
        for (PetscInt i = 0; i < N; i++) {
          v[2 * i]     = ux[q * N + i] + G[0] * e[2 * i] + G[1] * e[2 * i + 1];
          v[2 * i + 1] = uy[q * N + i] + G[3] * e[2 * i] + G[4] * e[2 * i + 1];
        }
      }
    }
    PetscFunctionReturn(0);
  }
  /* dim 3 or local drag: each direction by itself, one pass over the unordered pairs */
  for (PetscInt q = 0; q < k; q++) {
    const PetscReal *e = &dR[q * ld];
    PetscReal       *v = &dV[q * ld], *g = f->jvw + N * 45;
    ForceBandApply(N, dim, band, e, g);
    for (PetscInt c = 0; c < n; c++) v[c] = f->mu0 * g[c];
    if (f->hydro == FILAMENT_HYDRO_RPY)
      for (PetscInt i = 0; i < N; i++)
        for (PetscInt j = i + 1; j < N; j++) {
          PetscReal r[3] = {0, 0, 0}, er[3] = {0, 0, 0}, A, C, dA, dC, iR;
          for (PetscInt c = 0; c < dim; c++) {
            r[c]  = R[i * dim + c] - R[j * dim + c];
            er[c] = e[i * dim + c] - e[j * dim + c];
          }
          RPYCoefficients(PetscSqrtReal(Dot(dim, r, r)), f->d, f->mu0, &A, &C, &dA, &dC, &iR);
          const PetscReal s = Dot(dim, r, er) * iR;
          /* bead i from bead j's force, then j from i's (r, e change sign) */
          for (PetscInt side = 0; side < 2; side++) {
            const PetscInt   a = side ? j : i, b = side ? i : j;
            const PetscReal  sg = side ? -1 : 1, *Fb = &F[b * dim], *gb = &g[b * dim];
            const PetscReal  rF = sg * Dot(dim, r, Fb), w = dC * s * rF + C * sg * (Dot(dim, er, Fb) + Dot(dim, r, gb));
            for (PetscInt c = 0; c < dim; c++)
              v[a * dim + c] += dA * s * Fb[c] + A * gb[c] + w * sg * r[c] + C * rF * sg * er[c];
          }
        }
    for (PetscInt i = 0; i < N; i++)
      for (PetscInt a = 0; a < dim; a++)
        for (PetscInt b = 0; b < dim; b++) v[i * dim + a] += G[a * 3 + b] * e[i * dim + b];
  }
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentVelocityJacobianApply(Filament f, PetscReal t, const PetscReal R[], PetscInt k, PetscInt ld,
                                             const PetscReal dR[], PetscReal dV[])
{
  PetscReal G[9];

  PetscFunctionBeginUser;
  PetscCall(FilamentFlowGradient(f, t, G));
  PetscCall(VelocityJacobianApply(f, G, R, k, ld, dR, dV));
  PetscFunctionReturn(0);
}

/* (dV/dR) dR of FilamentVelocityInFrame(), in the same axes */
PetscErrorCode FilamentVelocityJacobianApplyInFrame(Filament f, PetscReal t, PetscReal theta, const PetscReal R[],
                                                    PetscInt k, PetscInt ld, const PetscReal dR[], PetscReal dV[])
{
  PetscReal G[9];

  PetscFunctionBeginUser;
  PetscCall(FilamentFlowGradientInFrame(f, t, theta, G, NULL, NULL));
  PetscCall(VelocityJacobianApply(f, G, R, k, ld, dR, dV));
  PetscFunctionReturn(0);
}

/* ---------------------------------------------------------------- observables */

/* kappa_i = (2/a) tan(theta_i/2), theta_i the signed turning angle between bonds i-1 and i (sign of z of u_{i-1} x
 * u_i). */
PetscErrorCode FilamentCurvature(Filament f, const PetscReal R[], PetscReal kappa[])
{
  const PetscInt N = f->N, dim = f->dim;

  PetscFunctionBeginUser;
  for (PetscInt i = 1; i < N - 1; i++) {
    PetscReal p[3] = {0, 0, 0}, q[3] = {0, 0, 0}, cz, cr[3], dot, th;
    for (PetscInt c = 0; c < dim; c++) {
      p[c] = R[i * dim + c] - R[(i - 1) * dim + c];
      q[c] = R[(i + 1) * dim + c] - R[i * dim + c];
    }
    cr[0] = p[1] * q[2] - p[2] * q[1];
    cr[1] = p[2] * q[0] - p[0] * q[2];
    cr[2] = p[0] * q[1] - p[1] * q[0];
    dot   = Dot(3, p, q);
    cz    = dim == 2 ? cr[2] : PetscSqrtReal(Dot(3, cr, cr)) * (cr[2] < 0 ? -1 : 1);
    th    = PetscAtan2Real(cz, dot);
    kappa[i - 1] = 2 / f->a * PetscTanReal(th / 2);
  }
  PetscFunctionReturn(0);
}

/* Inverse map: bead 0 at the origin, bond 0 along -init_angle, bond lengths a, theta_i = 2 atan(a kappa_i/2). Planar.
 */
PetscErrorCode FilamentFromCurvature(Filament f, const PetscReal kappa[], PetscReal R[])
{
  const PetscInt N = f->N, dim = f->dim;
  PetscReal      phi = f->init_angle;

  PetscFunctionBeginUser;
  PetscCall(PetscArrayzero(R, N * dim));
  for (PetscInt i = 0; i < N - 1; i++) {
    if (i > 0) phi += 2 * PetscAtanReal(f->a * kappa[i - 1] / 2);
    R[(i + 1) * dim + 0] = R[i * dim + 0] + f->a * PetscCosReal(phi);
    R[(i + 1) * dim + 1] = R[i * dim + 1] + f->a * PetscSinReal(phi);
  }
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentBondStrain(Filament f, const PetscReal R[], PetscReal *maxstrain)
{
  const PetscInt dim = f->dim;
  PetscReal      m   = 0;

  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < f->N - 1; i++) {
    PetscReal b[3] = {0, 0, 0};
    for (PetscInt c = 0; c < dim; c++) b[c] = R[(i + 1) * dim + c] - R[i * dim + c];
    m = PetscMax(m, PetscAbsReal(PetscSqrtReal(Dot(dim, b, b)) / f->a - 1));
  }
  *maxstrain = m;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentMinDistance(Filament f, const PetscReal R[], PetscReal *dmin)
{
  const PetscInt dim = f->dim;
  PetscReal      m   = PETSC_MAX_REAL;

  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < f->N; i++)
    for (PetscInt j = i + 2; j < f->N; j++) {
      PetscReal r[3] = {0, 0, 0};
      for (PetscInt c = 0; c < dim; c++) r[c] = R[i * dim + c] - R[j * dim + c];
      m = PetscMin(m, Dot(dim, r, r));
    }
  *dmin = f->N > 2 ? PetscSqrtReal(m) / f->d : 0;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentOrientation(Filament f, const PetscReal R[], PetscReal *angle)
{
  const PetscInt dim = f->dim, e = (f->N - 1) * dim;

  PetscFunctionBeginUser;
  *angle = PetscAtan2Real(R[e + 1] - R[1], R[e] - R[0]);
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentInitialState(Filament f, PetscReal R[])
{
  const PetscInt  N = f->N, dim = f->dim;
  const PetscReal ex = PetscCosReal(f->init_angle), ey = PetscSinReal(f->init_angle);

  PetscFunctionBeginUser;
  PetscCall(PetscArrayzero(R, N * dim));
  for (PetscInt i = 0; i < N; i++) {
    const PetscReal s = i * f->a, w = f->init_perturb * PetscSinReal(f->init_perturb_mode * PETSC_PI * i / (N - 1));
    R[i * dim + 0] = s * ex - w * ey;
    R[i * dim + 1] = s * ey + w * ex;
  }
  PetscFunctionReturn(0);
}

/* Filament CUDA backend: the batched right-hand side V = M(R) F(R) + G R through cuda/ofcuda, installed as the
   table FilamentOpsCUDA by FilamentSetUp(), and the device step (FilamentCUDAStep*). Host side only; the kernels know
   nothing of PETSc. In a build without CUDA every entry but the availability, the destroys, the statistics and the
   solver's choice fails loudly rather than falling back to the CPU. */
#include <private/filamentimpl.h>

#if defined(ORBITFIND_HAVE_CUDA)
  #include <limits.h>
  #include <ofcuda.h>

  #if !defined(PETSC_USE_REAL_DOUBLE)
    #error "the CUDA backend computes in double precision: PetscReal must be double"
  #endif

  /* ofcuda returns cudaError_t codes; turn them into PETSc errors that carry the CUDA text */
#  define OFCUDACall(...)                                                                                 \
    do {                                                                                                  \
      int ofcuda_ierr_ = (__VA_ARGS__);                                                                   \
      PetscCheck(!ofcuda_ierr_, PETSC_COMM_SELF, PETSC_ERR_LIB, "CUDA error %d (%s) in %s", ofcuda_ierr_, \
                 ofcuda_error_string(ofcuda_ierr_), #__VA_ARGS__);                                        \
    } while (0)

PetscErrorCode FilamentCUDAAvailable(PetscBool *avail)
{
  PetscFunctionBeginUser;
  *avail = ofcuda_device_count() > 0 ? PETSC_TRUE : PETSC_FALSE;
  PetscFunctionReturn(0);
}

/* Device i of the visible ones for rank r of PETSC_COMM_WORLD: r mod count (several ranks may share one) */
static PetscErrorCode BindDevice(Filament f)
{
  PetscMPIInt rank;
  int         count = ofcuda_device_count();

  PetscFunctionBeginUser;
  PetscCheck(count > 0, f->comm, PETSC_ERR_SUP,
             "the CUDA backend needs a CUDA device and none is visible to this process (driver missing, or "
             "CUDA_VISIBLE_DEVICES empty): use -mobility_type cpu and -integ_jacobian_type cpu");
  PetscCallMPI(MPI_Comm_rank(PETSC_COMM_WORLD, &rank));
  OFCUDACall(ofcuda_set_device(rank % count));
  PetscCall(PetscInfo(NULL, "rank %d uses CUDA device %d of %d\n", rank, rank % count, count));
  PetscFunctionReturn(0);
}

static PetscErrorCode DestroyCUDA(Filament f)
{
  PetscFunctionBeginUser;
  if (f->cuda) OFCUDACall(ofcuda_destroy((ofcuda_ctx *)f->cuda));
  f->cuda = NULL;
  f->nens = 0;
  PetscCall(PetscFree(f->ensBH));
  PetscFunctionReturn(0);
}

static PetscErrorCode SetUpCUDA(Filament f)
{
  ofcuda_ctx *ctx;

  PetscFunctionBeginUser;
  PetscCheck(ofcuda_device_count() > 0, f->comm, PETSC_ERR_SUP,
             "-mobility_type cuda: no CUDA device is visible to this process (driver missing, or CUDA_VISIBLE_DEVICES "
             "empty); use -mobility_type cpu");
  PetscCall(DestroyCUDA(f)); /* N or dim may have changed since the last SetUp */
  PetscCall(BindDevice(f));
  OFCUDACall(ofcuda_create((int)f->N, (int)f->dim, 1, &ctx));
  f->cuda = ctx;
  PetscFunctionReturn(0);
}

static PetscErrorCode VelocityBatchCUDA(Filament f, PetscInt nb, PetscReal t, const PetscReal R[], PetscReal V[])
{
  PetscReal G[9];

  PetscFunctionBeginUser;
  PetscCheck(f->cuda, f->comm, PETSC_ERR_ORDER, "FilamentSetUp() has not set up the CUDA velocity");
  PetscCheck(nb >= 1 && nb <= INT_MAX, f->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "Batch size %" PetscInt_FMT " out of range for the CUDA backend", nb);
  PetscCall(FilamentFlowGradient(f, t, G));
  OFCUDACall(ofcuda_velocity((ofcuda_ctx *)f->cuda, (int)nb, R, G, f->a, f->d, f->B, f->H, f->mu0,
                             f->hydro == FILAMENT_HYDRO_LOCAL ? 1 : 0, V));
  PetscFunctionReturn(0);
}

/* One launch for filaments that differ only in stiffness (FilamentVelocityEnsemble checked that), on fil[0]'s context.
 */
static PetscErrorCode VelocityEnsembleCUDA(PetscInt nb, const Filament fil[], PetscReal t, const PetscReal R[],
                                           PetscReal V[])
{
  Filament  f = fil[0];
  PetscReal G[9];

  PetscFunctionBeginUser;
  PetscCheck(f->cuda, f->comm, PETSC_ERR_ORDER, "FilamentSetUp() has not set up the CUDA velocity");
  PetscCheck(nb >= 1 && nb <= INT_MAX, f->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "Ensemble size %" PetscInt_FMT " out of range for the CUDA backend", nb);
  if (nb > f->nens) { /* the members' stiffness, kept on member 0 so that a right-hand side allocates nothing */
    PetscCall(PetscFree(f->ensBH));
    PetscCall(PetscMalloc1(2 * nb, &f->ensBH));
    f->nens = nb;
  }
  for (PetscInt b = 0; b < nb; b++) {
    f->ensBH[b]      = fil[b]->B;
    f->ensBH[nb + b] = fil[b]->H;
  }
  PetscCall(FilamentFlowGradient(f, t, G));
  OFCUDACall(ofcuda_velocity_stiffness((ofcuda_ctx *)f->cuda, (int)nb, R, f->ensBH, f->ensBH + nb, G, f->a, f->d,
                                       f->mu0, f->hydro == FILAMENT_HYDRO_LOCAL ? 1 : 0, V));
  PetscFunctionReturn(0);
}

/* The device step, created on first use: on the GPU, or with f->step_emulate the same object on the host (BLAS,
   LAPACK, the kernels' per-block code), so that a machine without a GPU runs every part of the device step's path
   (tests, -integ_jacobian_emulate). */
static PetscErrorCode StepNew(Filament f, ofcuda_step **s)
{
  PetscFunctionBeginUser;
  if (f->step_emulate) OFCUDACall(ofcuda_step_create_host((int)f->N, (int)f->dim, s));
  else {
    if (!f->cuda) PetscCall(BindDevice(f));
    OFCUDACall(ofcuda_step_create((int)f->N, (int)f->dim, s));
  }
  PetscFunctionReturn(0);
}

static PetscErrorCode StepGet(Filament f, ofcuda_step **s)
{
  PetscFunctionBeginUser;
  if (!f->cudastep) {
    ofcuda_step *c;
    PetscCall(StepNew(f, &c));
    f->cudastep = c;
    OFCUDACall(ofcuda_step_set_solver(c, (int)f->step_solver)); /* FilamentStepSolver has ofcuda's order */
  }
  *s = (ofcuda_step *)f->cudastep;
  PetscFunctionReturn(0);
}

/* P = shift I - J(R, t) assembled into the step object s: the forces and the flow's rate on the host, as for the CPU
   Jacobian; the force band by the step object itself (on the device one kernel, with no band to send), or with
   $OFCUDA_HOST_BAND set (benchmarks) on the host */
static PetscErrorCode AssembleInto(Filament f, ofcuda_step *s, PetscReal t, const PetscReal R[], PetscReal shift)
{
  const PetscInt N = f->N, dim = f->dim, n = N * dim;
  PetscReal      G[9], dG[9], *dGR;
  static int     host_band = -1; /* $OFCUDA_HOST_BAND, read once: this runs every step */

  PetscFunctionBeginUser;
  if (host_band < 0) host_band = getenv("OFCUDA_HOST_BAND") ? 1 : 0;
  if (!f->band) PetscCall(PetscMalloc1(N * 45 + n, &f->band));
  dGR = f->band + N * 45;
  PetscCall(FilamentForces(f, R, f->F));
  if (host_band) PetscCall(FilamentForceJacobianBand(f, R, f->band));
  else OFCUDACall(ofcuda_step_set_elastic(s, f->a, f->B, f->H));
  PetscCall(FilamentFlowGradient(f, t, G));
  PetscCall(FilamentFlowGradientRate(f, t, dG));
  for (PetscInt i = 0; i < N; i++)
    for (PetscInt r = 0; r < dim; r++) {
      PetscReal sum = 0;
      for (PetscInt c = 0; c < dim; c++) sum += dG[r * 3 + c] * R[i * dim + c];
      dGR[i * dim + r] = sum;
    }
  OFCUDACall(ofcuda_step_assemble(s, R, f->F, host_band ? f->band : NULL, dGR, G, f->d, f->mu0,
                                  f->hydro == FILAMENT_HYDRO_LOCAL ? 1 : 0, shift));
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentCUDAStepAssemble(Filament f, PetscReal t, const PetscReal R[], PetscReal shift)
{
  ofcuda_step *s;

  PetscFunctionBeginUser;
  PetscCall(StepGet(f, &s));
  PetscCall(AssembleInto(f, s, t, R, shift));
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentCUDAStepGetMatrix(Filament f, PetscReal P[])
{
  PetscFunctionBeginUser;
  PetscCheck(f->cudastep, f->comm, PETSC_ERR_ORDER, "FilamentCUDAStepAssemble() has not been called");
  OFCUDACall(ofcuda_step_get_matrix((ofcuda_step *)f->cudastep, P));
  PetscFunctionReturn(0);
}

/* Factor and solve in two halves (see ofcuda_step_factor_start in ofcuda.h): the Ensemble starts every member's and
   then waits for each, so that their device work overlaps. */
PetscErrorCode FilamentCUDAStepFactorStart(Filament f)
{
  PetscFunctionBeginUser;
  PetscCheck(f->cudastep, f->comm, PETSC_ERR_ORDER, "FilamentCUDAStepAssemble() has not been called");
  OFCUDACall(ofcuda_step_factor_start((ofcuda_step *)f->cudastep));
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentCUDAStepFactorFinish(Filament f, PetscBool *singular)
{
  int sing = 0;

  PetscFunctionBeginUser;
  OFCUDACall(ofcuda_step_factor_finish((ofcuda_step *)f->cudastep, &sing));
  *singular = sing ? PETSC_TRUE : PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentCUDAStepFactor(Filament f, PetscBool *singular)
{
  PetscFunctionBeginUser;
  PetscCall(FilamentCUDAStepFactorStart(f));
  PetscCall(FilamentCUDAStepFactorFinish(f, singular));
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentCUDAStepSolveStart(Filament f, const PetscReal b[])
{
  PetscFunctionBeginUser;
  PetscCheck(f->cudastep, f->comm, PETSC_ERR_ORDER, "FilamentCUDAStepFactor() has not been called");
  OFCUDACall(ofcuda_step_solve_start((ofcuda_step *)f->cudastep, b));
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentCUDAStepSolveFinish(Filament f, PetscReal x[])
{
  PetscFunctionBeginUser;
  OFCUDACall(ofcuda_step_solve_finish((ofcuda_step *)f->cudastep, x));
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentCUDAStepSolve(Filament f, const PetscReal b[], PetscReal x[])
{
  PetscFunctionBeginUser;
  PetscCall(FilamentCUDAStepSolveStart(f, b));
  PetscCall(FilamentCUDAStepSolveFinish(f, x));
  PetscFunctionReturn(0);
}

/* The resident step's callbacks: the flow gradient at a stage's time (for the device velocity the stages launch
   themselves) and, with the emulated step, the filament's own velocity on the host arrays. A PETSc error is kept for
   the caller, which raises it. */
typedef struct {
  Filament       f;
  PetscErrorCode perr;
} StageRHSCtx;

  #define STAGE_RHS_PETSC_ERROR (-1)

static int StageRHS(void *ctx, int stage, double tau, const double *Y, double *V)
{
  StageRHSCtx *c = (StageRHSCtx *)ctx;

  (void)stage;
  c->perr = FilamentVelocity(c->f, tau, Y, V);
  return c->perr ? STAGE_RHS_PETSC_ERROR : 0;
}

static int StageGradient(void *ctx, double tau, double G[9])
{
  StageRHSCtx *c = (StageRHSCtx *)ctx;
  c->perr        = FilamentFlowGradient(c->f, tau, G);
  return c->perr ? STAGE_RHS_PETSC_ERROR : 0;
}

PetscErrorCode FilamentCUDAStepStages(Filament f, PetscInt stages, const PetscReal a[], const PetscReal C[],
                                      const PetscReal m[], PetscReal h, const PetscReal X0[], PetscReal X1[],
                                      PetscReal ulast[], PetscBool graph, PetscBool *done)
{
  StageRHSCtx c = {f, 0};
  int         ok = 0, ierr;

  PetscFunctionBeginUser;
  *done = PETSC_FALSE;
  PetscCheck(f->cudastep, f->comm, PETSC_ERR_ORDER, "FilamentCUDAStepFactor() has not been called");
  if (!f->step_emulate && !f->cuda) PetscFunctionReturn(0); /* the velocity on the CPU: the stages stay there too */
  /* on the device the stages call the velocity kernel themselves (and can be one graph); emulated, StageRHS */
  OFCUDACall(ofcuda_step_set_velocity((ofcuda_step *)f->cudastep, f->step_emulate ? NULL : (ofcuda_ctx *)f->cuda, f->a,
                                      f->d, f->B, f->H, f->mu0, f->hydro == FILAMENT_HYDRO_LOCAL ? 1 : 0,
                                      StageGradient, &c, graph ? 1 : 0));
  ierr = ofcuda_step_stages((ofcuda_step *)f->cudastep, (int)stages, a, C, m, h, X0, StageRHS, &c, X1, ulast, &ok);
  if (ierr == STAGE_RHS_PETSC_ERROR) {
    PetscCheck(c.perr, f->comm, PETSC_ERR_PLIB, "the stage right-hand side failed without an error code");
    SETERRQ(f->comm, c.perr, "the right-hand side of a resident stage failed");
  }
  OFCUDACall(ierr);
  *done = ok ? PETSC_TRUE : PETSC_FALSE;
  PetscFunctionReturn(0);
}

/* A new solver (the statistics restart) for the steps from here on; the same solver changes nothing */
PetscErrorCode FilamentCUDAStepSetSolver(Filament f, FilamentStepSolver solver)
{
  PetscFunctionBeginUser;
  if (solver == f->step_solver) PetscFunctionReturn(0);
  f->step_solver = solver;
  if (f->cudastep) OFCUDACall(ofcuda_step_set_solver((ofcuda_step *)f->cudastep, (int)solver));
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentCUDAStepGetStats(Filament f, FilamentStepStats *st)
{
  ofcuda_step_stats c;

  PetscFunctionBeginUser;
  PetscCall(PetscMemzero(st, sizeof(*st)));
  if (!f->cudastep) PetscFunctionReturn(0);
  OFCUDACall(ofcuda_step_get_stats((ofcuda_step *)f->cudastep, &c));
  st->factors     = c.factors;
  st->steps       = c.steps;
  st->redone      = c.redone;
  st->graphs      = c.graphs;
  st->graph_error = c.graph_error;
  st->fresh       = c.fresh;
  st->updates     = c.updates;
  st->solves      = c.solves;
  st->corrections = c.corrections;
  st->late        = c.late;
  st->fallbacks   = c.fallbacks;
  st->rescued     = c.rescued;
  st->emax        = c.emax;
  st->bemax       = c.bemax;
  PetscFunctionReturn(0);
}

/* The block tangent on its own step object, so that the map's device step (its inverse and statistics) is left as it
   is. Per step: W = I/(h gamma) - J(X0) assembled and LU-factored once; per stage the base stage (its velocity on
   the host, one solve with W), J(Y_i) assembled and applied to the k stage-argument tangents as one GEMM, K_i as the
   central difference of two assembled Jacobians along u_i applied as one GEMM, and one solve with k right-hand sides.
   Only the base step's vectors cross to the device; the k directions stay there for all nsteps steps. */
PetscErrorCode FilamentCUDATangentSteps(Filament f, PetscInt stages, PetscReal gamma, const PetscReal a[],
                                        const PetscReal C[], const PetscReal m[], PetscInt nsteps, const PetscReal h[],
                                        PetscReal kstep, PetscReal x[], PetscInt k, PetscReal dx[])
{
  const PetscInt n = f->N * f->dim, nx = n + 1, s = stages;
  ofcuda_step   *blk;
  PetscReal     *y, *v, *u, ai[8], ci[8];

  PetscFunctionBeginUser;
  PetscCheck(stages >= 1 && stages <= 8, f->comm, PETSC_ERR_ARG_OUTOFRANGE, "the block tangent takes 1 to 8 stages");
  if (!f->cudablock) {
    PetscCall(StepNew(f, &blk));
    f->cudablock = blk;
  }
  blk = (ofcuda_step *)f->cudablock;
  PetscCall(PetscMalloc3(nx, &y, nx, &v, s * nx, &u));
  OFCUDACall(ofcuda_step_block_set(blk, (int)k, (int)s, dx));
  for (PetscInt q = 0; q < nsteps; q++) {
    int singular;
    PetscCall(AssembleInto(f, blk, x[n], x, 1 / (h[q] * gamma)));
    OFCUDACall(ofcuda_step_block_factor(blk, &singular));
    PetscCheck(!singular, f->comm, PETSC_ERR_MAT_LU_ZRPVT, "the tangent's step matrix is singular (device LU)");
    for (PetscInt i = 0; i < s; i++) {
      PetscReal *ui = &u[i * nx], unrm = 0;

      PetscCall(PetscArraycpy(y, x, nx));
      for (PetscInt j = 0; j < i; j++) {
        ai[j] = a[i * s + j], ci[j] = C[i * s + j] / h[q];
        if (ai[j] != 0)
          for (PetscInt c = 0; c < nx; c++) y[c] += ai[j] * u[j * nx + c];
      }
      /* the tangent's stage: U_i = sum_j (C_ij/h) U_j + J(Y_i) dY_i, with P = -J(Y_i) assembled */
      PetscCall(AssembleInto(f, blk, y[n], y, 0));
      OFCUDACall(ofcuda_step_block_stage(blk, (int)i, (int)k, ai, ci, -1));
      /* the base stage, as TSStep_Rodas5P takes it */
      PetscCall(FilamentVelocity(f, y[n], y, v));
      v[n] = 1;
      for (PetscInt j = 0; j < i; j++)
        for (PetscInt c = 0; c < nx; c++) v[c] += ci[j] * u[j * nx + c];
      OFCUDACall(ofcuda_step_block_solve1(blk, v, ui));
      /* K_i dX0 = (J(X0 + t u_i) - J(X0 - t u_i)) / (2 t) dX0 = -(P+ - P-) / (2 t) dX0 */
      for (PetscInt c = 0; c < nx; c++) unrm = PetscMax(unrm, PetscAbsReal(ui[c]));
      if (unrm > 0) {
        const PetscReal t = kstep * f->a / unrm;
        for (PetscInt c = 0; c < nx; c++) y[c] = x[c] + t * ui[c];
        PetscCall(AssembleInto(f, blk, y[n], y, 0));
        OFCUDACall(ofcuda_step_block_keep(blk));
        for (PetscInt c = 0; c < nx; c++) y[c] = x[c] - t * ui[c];
        PetscCall(AssembleInto(f, blk, y[n], y, 0));
        OFCUDACall(ofcuda_step_block_diff(blk, (int)i, (int)k, -1 / (2 * t)));
      }
      OFCUDACall(ofcuda_step_block_stage_solve(blk, (int)i, (int)k));
    }
    for (PetscInt i = 0; i < s; i++)
      for (PetscInt c = 0; c < nx; c++) x[c] += m[i] * u[i * nx + c];
    OFCUDACall(ofcuda_step_block_advance(blk, (int)s, (int)k, m));
  }
  OFCUDACall(ofcuda_step_block_get(blk, (int)k, dx));
  PetscCall(PetscFree3(y, v, u));
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentCUDAStepDestroy(Filament f)
{
  PetscFunctionBeginUser;
  if (f->cudastep) OFCUDACall(ofcuda_step_destroy((ofcuda_step *)f->cudastep));
  if (f->cudablock) OFCUDACall(ofcuda_step_destroy((ofcuda_step *)f->cudablock));
  f->cudastep = f->cudablock = NULL;
  PetscCall(PetscFree(f->band));
  PetscFunctionReturn(0);
}

const FilamentOps FilamentOpsCUDA = {FILAMENT_MOBILITY_CUDA, "cuda (GPU)", FilamentCUDAAvailable, SetUpCUDA,
                                     DestroyCUDA, VelocityBatchCUDA, VelocityEnsembleCUDA};

#else /* !ORBITFIND_HAVE_CUDA */

#  define FILAMENT_NO_CUDA_MSG                                                                                      \
    "orbitfind was built without CUDA (nvcc not found at configure time): -mobility_type cuda is unavailable; use " \
    "-mobility_type cpu"

PetscErrorCode FilamentCUDAAvailable(PetscBool *avail)
{
  PetscFunctionBeginUser;
  *avail = PETSC_FALSE;
  PetscFunctionReturn(0);
}

static PetscErrorCode SetUpCUDA(Filament f)
{
  PetscFunctionBeginUser;
  SETERRQ(f->comm, PETSC_ERR_SUP, FILAMENT_NO_CUDA_MSG);
}

static PetscErrorCode VelocityBatchCUDA(Filament f, PetscInt nb, PetscReal t, const PetscReal R[], PetscReal V[])
{
  PetscFunctionBeginUser;
  (void)nb;
  (void)t;
  (void)R;
  (void)V;
  SETERRQ(f->comm, PETSC_ERR_SUP, FILAMENT_NO_CUDA_MSG);
}

static PetscErrorCode VelocityEnsembleCUDA(PetscInt nb, const Filament fil[], PetscReal t, const PetscReal R[],
                                           PetscReal V[])
{
  PetscFunctionBeginUser;
  (void)nb;
  (void)t;
  (void)R;
  (void)V;
  SETERRQ(fil[0]->comm, PETSC_ERR_SUP, FILAMENT_NO_CUDA_MSG);
}

PetscErrorCode FilamentCUDAStepAssemble(Filament f, PetscReal t, const PetscReal R[], PetscReal shift)
{
  PetscFunctionBeginUser;
  (void)t;
  (void)R;
  (void)shift;
  SETERRQ(f->comm, PETSC_ERR_SUP,
          "orbitfind was built without CUDA (nvcc not found at configure time): -integ_jacobian_type cuda is "
          "unavailable; use -integ_jacobian_type cpu");
}

PetscErrorCode FilamentCUDAStepSetSolver(Filament f, FilamentStepSolver solver)
{
  PetscFunctionBeginUser;
  f->step_solver = solver;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentCUDAStepGetStats(Filament f, FilamentStepStats *st)
{
  PetscFunctionBeginUser;
  (void)f;
  PetscCall(PetscMemzero(st, sizeof(*st)));
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentCUDAStepGetMatrix(Filament f, PetscReal P[])
{
  PetscFunctionBeginUser;
  (void)P;
  SETERRQ(f->comm, PETSC_ERR_SUP, FILAMENT_NO_CUDA_MSG);
}

PetscErrorCode FilamentCUDAStepFactorStart(Filament f)
{
  PetscFunctionBeginUser;
  SETERRQ(f->comm, PETSC_ERR_SUP, FILAMENT_NO_CUDA_MSG);
}

PetscErrorCode FilamentCUDAStepFactorFinish(Filament f, PetscBool *singular)
{
  PetscFunctionBeginUser;
  (void)singular;
  SETERRQ(f->comm, PETSC_ERR_SUP, FILAMENT_NO_CUDA_MSG);
}

PetscErrorCode FilamentCUDAStepSolveStart(Filament f, const PetscReal b[])
{
  PetscFunctionBeginUser;
  (void)b;
  SETERRQ(f->comm, PETSC_ERR_SUP, FILAMENT_NO_CUDA_MSG);
}

PetscErrorCode FilamentCUDAStepSolveFinish(Filament f, PetscReal x[])
{
  PetscFunctionBeginUser;
  (void)x;
  SETERRQ(f->comm, PETSC_ERR_SUP, FILAMENT_NO_CUDA_MSG);
}

PetscErrorCode FilamentCUDAStepFactor(Filament f, PetscBool *singular)
{
  PetscFunctionBeginUser;
  (void)singular;
  SETERRQ(f->comm, PETSC_ERR_SUP, FILAMENT_NO_CUDA_MSG);
}

PetscErrorCode FilamentCUDAStepStages(Filament f, PetscInt stages, const PetscReal a[], const PetscReal C[],
                                      const PetscReal m[], PetscReal h, const PetscReal X0[], PetscReal X1[],
                                      PetscReal ulast[], PetscBool graph, PetscBool *done)
{
  PetscFunctionBeginUser;
  (void)stages, (void)a, (void)C, (void)m, (void)h, (void)X0, (void)X1, (void)ulast, (void)graph;
  *done = PETSC_FALSE;
  SETERRQ(f->comm, PETSC_ERR_SUP, FILAMENT_NO_CUDA_MSG);
}

PetscErrorCode FilamentCUDAStepSolve(Filament f, const PetscReal b[], PetscReal x[])
{
  PetscFunctionBeginUser;
  (void)b;
  (void)x;
  SETERRQ(f->comm, PETSC_ERR_SUP, FILAMENT_NO_CUDA_MSG);
}

PetscErrorCode FilamentCUDATangentSteps(Filament f, PetscInt stages, PetscReal gamma, const PetscReal a[],
                                        const PetscReal C[], const PetscReal m[], PetscInt nsteps, const PetscReal h[],
                                        PetscReal kstep, PetscReal x[], PetscInt k, PetscReal dx[])
{
  PetscFunctionBeginUser;
  (void)stages, (void)gamma, (void)a, (void)C, (void)m, (void)nsteps, (void)h, (void)kstep, (void)x, (void)k, (void)dx;
  SETERRQ(f->comm, PETSC_ERR_SUP, FILAMENT_NO_CUDA_MSG);
}

static PetscErrorCode DestroyCUDA(Filament f)
{
  PetscFunctionBeginUser;
  f->cuda = NULL;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentCUDAStepDestroy(Filament f)
{
  PetscFunctionBeginUser;
  f->cudastep = NULL;
  PetscFunctionReturn(0);
}

const FilamentOps FilamentOpsCUDA = {FILAMENT_MOBILITY_CUDA, "cuda (GPU)", FilamentCUDAAvailable, SetUpCUDA,
                                     DestroyCUDA, VelocityBatchCUDA, VelocityEnsembleCUDA};

#endif

/* ofcuda_step: the implicit step's linear algebra for one filament on the device (see ofcuda.h).
   A Rosenbrock step factors P = shift I - J once and solves with it once per stage, where J is the dense Jacobian
   of the autonomous system (V(R, tau), 1). On the host that is a dense assembly and a dense LU of order N dim + 1
   per step, ~20x the cost of the right-hand side at N = 256 (bench/RESULTS.md), so the GPU velocity alone changes
   little. Here P is assembled by two kernels, factored by cuSOLVER's getrf and solved by getrs, and never leaves
   the device; per step the host sends R, the forces F and the banded force Jacobian (O(N), computed on the host
   as for the CPU path) and per stage one vector each way.
   cuSOLVER is loaded with dlopen() on first use, so that a build with CUDA runs everywhere (the CPU path and
   the GPU velocity need only the CUDA runtime, linked statically) and the bundle for the device need not carry
   its 140 MB: ofcuda_step_create() fails with a message naming the library when it is missing. */
#include "ofcuda.h"

#include <cuda_runtime.h>
#include <cusolverDn.h>
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define OFC_STEP_ERR_LOAD     100001 /* cuSOLVER could not be loaded */
#define OFC_STEP_ERR_CUSOLVER 100002 /* a cuSOLVER call failed */
#define OFC_STEP_ERR_ARG      100003 /* bad dim, N or hydro */

#define OFC_STEP_TRY(call) \
  do { \
    const int ofc_err_ = (int)(call); \
    if (ofc_err_) return ofc_err_; \
  } while (0)
#define OFC_SOLVER_TRY(call) \
  do { \
    if ((call) != CUSOLVER_STATUS_SUCCESS) return OFC_STEP_ERR_CUSOLVER; \
  } while (0)

/* ------------------------------------------------------------------ cuSOLVER, loaded at run time */

typedef cusolverStatus_t (*ofc_create_t)(cusolverDnHandle_t *);
typedef cusolverStatus_t (*ofc_destroy_t)(cusolverDnHandle_t);
typedef cusolverStatus_t (*ofc_setstream_t)(cusolverDnHandle_t, cudaStream_t);
typedef cusolverStatus_t (*ofc_getrf_bs_t)(cusolverDnHandle_t, int, int, double *, int, int *);
typedef cusolverStatus_t (*ofc_getrf_t)(cusolverDnHandle_t, int, int, double *, int, double *, int *, int *);
typedef cusolverStatus_t (*ofc_getrs_t)(cusolverDnHandle_t, cublasOperation_t, int, int, const double *, int, const int *, double *, int, int *);

static struct {
  int             tried, ok;
  char            why[512];
  ofc_create_t    create;
  ofc_destroy_t   destroy;
  ofc_setstream_t setstream;
  ofc_getrf_bs_t  getrf_bs;
  ofc_getrf_t     getrf;
  ofc_getrs_t     getrs;
} ofc_solver;

/* $OFCUDA_CUSOLVER first, then the loader's search path, then the toolkit's default place */
static int ofc_load_cusolver(void)
{
  const char *names[] = {getenv("OFCUDA_CUSOLVER"), "libcusolver.so.12", "libcusolver.so.11", "libcusolver.so", "/usr/local/cuda/lib64/libcusolver.so.12", "/usr/local/cuda/lib64/libcusolver.so.11"};
  void       *h       = NULL;

  if (ofc_solver.tried) return ofc_solver.ok ? 0 : OFC_STEP_ERR_LOAD;
  ofc_solver.tried = 1;
  for (unsigned i = 0; i < sizeof(names) / sizeof(names[0]) && !h; i++)
    if (names[i] && names[i][0]) h = dlopen(names[i], RTLD_NOW | RTLD_LOCAL);
  if (!h) {
    snprintf(ofc_solver.why, sizeof(ofc_solver.why), "cuSOLVER not found (libcusolver.so.12 from the CUDA toolkit; tried $OFCUDA_CUSOLVER, the loader path and /usr/local/cuda/lib64): %s", dlerror());
    return OFC_STEP_ERR_LOAD;
  }
  ofc_solver.create    = (ofc_create_t)dlsym(h, "cusolverDnCreate");
  ofc_solver.destroy   = (ofc_destroy_t)dlsym(h, "cusolverDnDestroy");
  ofc_solver.setstream = (ofc_setstream_t)dlsym(h, "cusolverDnSetStream");
  ofc_solver.getrf_bs  = (ofc_getrf_bs_t)dlsym(h, "cusolverDnDgetrf_bufferSize");
  ofc_solver.getrf     = (ofc_getrf_t)dlsym(h, "cusolverDnDgetrf");
  ofc_solver.getrs     = (ofc_getrs_t)dlsym(h, "cusolverDnDgetrs");
  if (!ofc_solver.create || !ofc_solver.destroy || !ofc_solver.setstream || !ofc_solver.getrf_bs || !ofc_solver.getrf || !ofc_solver.getrs) {
    snprintf(ofc_solver.why, sizeof(ofc_solver.why), "cuSOLVER was loaded but lacks the dense LU entries (cusolverDnDgetrf/getrs)");
    return OFC_STEP_ERR_LOAD;
  }
  ofc_solver.ok = 1;
  return 0;
}

extern "C" const char *ofcuda_step_error_string(int code)
{
  switch (code) {
  case OFC_STEP_ERR_LOAD:
    return ofc_solver.why[0] ? ofc_solver.why : "cuSOLVER could not be loaded";
  case OFC_STEP_ERR_CUSOLVER:
    return "a cuSOLVER call (dense LU) failed";
  case OFC_STEP_ERR_ARG:
    return "ofcuda_step: dim must be 2 or 3, N >= 3, hydro 0 (RPY) or 1 (local drag)";
  default:
    return NULL;
  }
}

/* ------------------------------------------------------------------ the assembly, shared by host and device */

struct ofc_step_params {
  int    N, ld, local; /* ld = N dim + 1, the order of P */
  double d, d2, mu0, nA, nC, shift;
  double G[9];
};

/* RPY pair coefficients M = A I + C r r^T and A', C' exactly as RPYCoefficients() in src/filament.c */
__host__ __device__ inline void ofc_step_rpy(const ofc_step_params &p, double R, double *A, double *C, double *dA, double *dC, double *iRout)
{
  const int    zero = R == 0, far = R >= p.d;
  const double iR = 1 / (zero ? p.d : R), iR2 = iR * iR, iR3 = iR2 * iR, iR4 = iR2 * iR2;
  *A     = zero ? p.mu0 : far ? iR + p.d2 * iR3 / 6 : p.mu0 + p.nA * R;
  *C     = zero ? 0 : far ? iR3 - 0.5 * p.d2 * iR4 * iR : p.nC * iR;
  *dA    = zero ? 0 : far ? -iR2 - 0.5 * p.d2 * iR4 : p.nA;
  *dC    = zero ? 0 : far ? -3 * iR4 + 2.5 * p.d2 * iR4 * iR2 : -p.nC * iR2;
  *iRout = iR;
}

/* Q(a, b) = d(M(r) F_j)_a / dr_b for r = R_i - R_j: the velocity of bead i from the force on bead j, differentiated
   (JacobianColumns2() and JacobianPairs() in src/filament.c) */
template <int DIM>
__host__ __device__ inline void ofc_step_q(const ofc_step_params &p, const double *Ri, const double *Rj, const double *Fj, double Q[DIM][DIM])
{
  double r[DIM], R2 = 0, rF = 0, A, C, dA, dC, iR;
  for (int c = 0; c < DIM; c++) {
    r[c] = Ri[c] - Rj[c];
    R2 += r[c] * r[c];
    rF += r[c] * Fj[c];
  }
  ofc_step_rpy(p, sqrt(R2), &A, &C, &dA, &dC, &iR);
  for (int a = 0; a < DIM; a++)
    for (int b = 0; b < DIM; b++) Q[a][b] = (dA * Fj[a] + dC * rF * r[a]) * r[b] * iR + C * (r[a] * Fj[b] + rF * (a == b));
}

/* Block (i, k) of P without its diagonal terms: -(sum_{j = k-2..k+2} M_ij (dF/dR)_jk - Q_ik), i.e. minus the
   off-diagonal part of J (M dF/dR, with dF/dR banded, and -(dM/dR) F). band: the CPU's band storage, block (j, k)
   at band[(5 j + k - j + 2) 9 + 3 r + c]. */
template <int DIM>
__host__ __device__ inline void ofc_step_block(const ofc_step_params &p, int i, int k, const double *R, const double *F, const double *band, double *P)
{
  double    blk[DIM][DIM];
  const int j0 = k - 2 < 0 ? 0 : k - 2, j1 = k + 2 > p.N - 1 ? p.N - 1 : k + 2;

  for (int a = 0; a < DIM; a++)
    for (int b = 0; b < DIM; b++) blk[a][b] = 0;
  for (int j = j0; j <= j1; j++) {
    const double *bb = &band[(5 * j + k - j + 2) * 9];
    double        A, C = 0, dA, dC, iR, r[DIM] = {0};
    if (p.local) A = i == j ? p.mu0 : 0;
    else {
      double R2 = 0;
      for (int c = 0; c < DIM; c++) {
        r[c] = R[i * DIM + c] - R[j * DIM + c];
        R2 += r[c] * r[c];
      }
      ofc_step_rpy(p, sqrt(R2), &A, &C, &dA, &dC, &iR);
    }
    if (A == 0) continue;
    for (int a = 0; a < DIM; a++)
      for (int b = 0; b < DIM; b++) {
        double s = 0;
        for (int c = 0; c < DIM; c++) s += (A * (a == c) + (p.local ? 0 : C * r[a] * r[c])) * bb[c * 3 + b];
        blk[a][b] += s;
      }
  }
  if (!p.local && k != i) {
    double Q[DIM][DIM];
    ofc_step_q<DIM>(p, &R[i * DIM], &R[k * DIM], &F[k * DIM], Q);
    for (int a = 0; a < DIM; a++)
      for (int b = 0; b < DIM; b++) blk[a][b] -= Q[a][b];
  }
  for (int a = 0; a < DIM; a++)
    for (int b = 0; b < DIM; b++) P[(size_t)(k * DIM + b) * p.ld + i * DIM + a] = -blk[a][b];
}

/* The rest of bead i's rows and columns, given D = sum_j Q_ij: the diagonal block gets -(D + G) and the shift, the
   time column -dGR (J's column dV/dtau = (dG/dt) R), the time row (tau' = 1 does not depend on the state) zero. */
template <int DIM>
__host__ __device__ inline void ofc_step_finish(const ofc_step_params &p, int i, const double D[DIM][DIM], const double *dGR, double *P)
{
  const int n = p.ld - 1;
  for (int a = 0; a < DIM; a++)
    for (int b = 0; b < DIM; b++) P[(size_t)(i * DIM + b) * p.ld + i * DIM + a] -= D[a][b] + p.G[a * 3 + b];
  for (int a = 0; a < DIM; a++) {
    P[(size_t)(i * DIM + a) * p.ld + i * DIM + a] += p.shift;
    P[(size_t)n * p.ld + i * DIM + a] = -dGR[i * DIM + a];
    P[(size_t)(i * DIM + a) * p.ld + n] = 0;
  }
  if (i == 0) P[(size_t)n * p.ld + n] = p.shift;
}

/* ------------------------------------------------------------------ kernels */

#define OFC_STEP_BX 128 /* beads i per block of the block kernel (threads), one column bead k per grid row */
#define OFC_STEP_DT 128 /* threads of the diagonal kernel, one block per bead */

template <int DIM>
__global__ void ofc_step_blocks_kernel(ofc_step_params p, const double *__restrict__ R, const double *__restrict__ F, const double *__restrict__ band, double *__restrict__ P)
{
  const int i = blockIdx.x * OFC_STEP_BX + threadIdx.x, k = blockIdx.y;
  if (i < p.N) ofc_step_block<DIM>(p, i, k, R, F, band, P);
}

/* D_i = sum_j Q_ij over the threads, then a fixed-order tree in shared memory (the same sum on every run) */
template <int DIM>
__global__ void ofc_step_diag_kernel(ofc_step_params p, const double *__restrict__ R, const double *__restrict__ F, const double *__restrict__ dGR, double *__restrict__ P)
{
  __shared__ double s[DIM * DIM][OFC_STEP_DT];
  const int         i = blockIdx.x, t = threadIdx.x;
  double            D[DIM][DIM];

  for (int a = 0; a < DIM; a++)
    for (int b = 0; b < DIM; b++) D[a][b] = 0;
  if (!p.local)
    for (int j = t; j < p.N; j += OFC_STEP_DT) {
      double Q[DIM][DIM];
      if (j == i) continue;
      ofc_step_q<DIM>(p, &R[i * DIM], &R[j * DIM], &F[j * DIM], Q);
      for (int a = 0; a < DIM; a++)
        for (int b = 0; b < DIM; b++) D[a][b] += Q[a][b];
    }
  for (int a = 0; a < DIM; a++)
    for (int b = 0; b < DIM; b++) s[a * DIM + b][t] = D[a][b];
  __syncthreads();
  for (int w = OFC_STEP_DT / 2; w > 0; w /= 2) {
    if (t < w)
      for (int q = 0; q < DIM * DIM; q++) s[q][t] += s[q][t + w];
    __syncthreads();
  }
  if (t == 0) {
    for (int a = 0; a < DIM; a++)
      for (int b = 0; b < DIM; b++) D[a][b] = s[a * DIM + b][0];
    ofc_step_finish<DIM>(p, i, D, dGR, P);
  }
}

/* ------------------------------------------------------------------ the object */

struct ofcuda_step {
  int                N, dim, n; /* n = N dim + 1: the order of P */
  cudaStream_t       stream;
  cusolverDnHandle_t solver;
  double            *dP, *dwork, *din, *dx; /* din: R, F, band, dGR (the assembly's inputs); dx: a solve's vector */
  double            *hin, *hx;              /* pinned staging for din and dx */
  int               *dpiv, *dinfo, *hinfo;
  int                lwork;
};

static size_t ofc_step_in_size(int N, int dim) { return (size_t)3 * N * dim + (size_t)45 * N; }

static ofc_step_params ofc_step_make_params(int N, int dim, const double G[9], double d, double mu0, int hydro, double shift)
{
  ofc_step_params p;
  p.N     = N;
  p.ld    = N * dim + 1;
  p.local = hydro == 1;
  p.d     = d;
  p.d2    = d * d;
  p.mu0   = mu0;
  p.nA    = -mu0 * 9 / (16 * d);
  p.nC    = mu0 * 3 / (16 * d);
  p.shift = shift;
  for (int q = 0; q < 9; q++) p.G[q] = G[q];
  return p;
}

extern "C" int ofcuda_step_create(int N, int dim, ofcuda_step **out)
{
  ofcuda_step *s;
  const size_t nin = ofc_step_in_size(N, dim);

  *out = NULL;
  if ((dim != 2 && dim != 3) || N < 3) return OFC_STEP_ERR_ARG;
  OFC_STEP_TRY(ofc_load_cusolver());
  s = (ofcuda_step *)calloc(1, sizeof(*s));
  if (!s) return (int)cudaErrorMemoryAllocation;
  s->N   = N;
  s->dim = dim;
  s->n   = N * dim + 1;
  *out   = s; /* from here on ofcuda_step_destroy() frees whatever was allocated */
  OFC_STEP_TRY(cudaStreamCreateWithFlags(&s->stream, cudaStreamNonBlocking));
  OFC_SOLVER_TRY(ofc_solver.create(&s->solver));
  OFC_SOLVER_TRY(ofc_solver.setstream(s->solver, s->stream));
  OFC_STEP_TRY(cudaMalloc(&s->dP, sizeof(double) * s->n * s->n));
  OFC_STEP_TRY(cudaMalloc(&s->din, sizeof(double) * nin));
  OFC_STEP_TRY(cudaMalloc(&s->dx, sizeof(double) * s->n));
  OFC_STEP_TRY(cudaMalloc(&s->dpiv, sizeof(int) * s->n));
  OFC_STEP_TRY(cudaMalloc(&s->dinfo, sizeof(int)));
  OFC_STEP_TRY(cudaMallocHost(&s->hin, sizeof(double) * nin));
  OFC_STEP_TRY(cudaMallocHost(&s->hx, sizeof(double) * s->n));
  OFC_STEP_TRY(cudaMallocHost(&s->hinfo, sizeof(int)));
  OFC_SOLVER_TRY(ofc_solver.getrf_bs(s->solver, s->n, s->n, s->dP, s->n, &s->lwork));
  OFC_STEP_TRY(cudaMalloc(&s->dwork, sizeof(double) * (s->lwork > 0 ? s->lwork : 1)));
  return 0;
}

extern "C" int ofcuda_step_destroy(ofcuda_step *s)
{
  if (!s) return 0;
  if (s->solver) ofc_solver.destroy(s->solver);
  cudaFree(s->dP);
  cudaFree(s->dwork);
  cudaFree(s->din);
  cudaFree(s->dx);
  cudaFree(s->dpiv);
  cudaFree(s->dinfo);
  cudaFreeHost(s->hin);
  cudaFreeHost(s->hx);
  cudaFreeHost(s->hinfo);
  if (s->stream) cudaStreamDestroy(s->stream);
  free(s);
  return (int)cudaGetLastError();
}

extern "C" int ofcuda_step_assemble(ofcuda_step *s, const double *R, const double *F, const double *band, const double *dGR, const double G[9], double d, double mu0, int hydro, double shift)
{
  const int             N = s->N, nd = N * s->dim;
  const ofc_step_params p = ofc_step_make_params(N, s->dim, G, d, mu0, hydro, shift);
  const size_t          nin = ofc_step_in_size(N, s->dim);
  double               *dR = s->din, *dF = dR + nd, *dGRd = dF + nd, *dband = dGRd + nd;
  const dim3            grid((N + OFC_STEP_BX - 1) / OFC_STEP_BX, N);

  if (hydro != 0 && hydro != 1) return OFC_STEP_ERR_ARG;
  OFC_STEP_TRY(cudaStreamSynchronize(s->stream)); /* the staging buffer may still feed the previous copy */
  memcpy(s->hin, R, sizeof(double) * nd);
  memcpy(s->hin + nd, F, sizeof(double) * nd);
  memcpy(s->hin + 2 * nd, dGR, sizeof(double) * nd);
  memcpy(s->hin + 3 * nd, band, sizeof(double) * 45 * N);
  OFC_STEP_TRY(cudaMemcpyAsync(s->din, s->hin, sizeof(double) * nin, cudaMemcpyHostToDevice, s->stream));
  if (s->dim == 2) {
    ofc_step_blocks_kernel<2><<<grid, OFC_STEP_BX, 0, s->stream>>>(p, dR, dF, dband, s->dP);
    ofc_step_diag_kernel<2><<<N, OFC_STEP_DT, 0, s->stream>>>(p, dR, dF, dGRd, s->dP);
  } else {
    ofc_step_blocks_kernel<3><<<grid, OFC_STEP_BX, 0, s->stream>>>(p, dR, dF, dband, s->dP);
    ofc_step_diag_kernel<3><<<N, OFC_STEP_DT, 0, s->stream>>>(p, dR, dF, dGRd, s->dP);
  }
  return (int)cudaGetLastError();
}

extern "C" int ofcuda_step_get_matrix(ofcuda_step *s, double *P)
{
  OFC_STEP_TRY(cudaMemcpyAsync(P, s->dP, sizeof(double) * s->n * s->n, cudaMemcpyDeviceToHost, s->stream));
  return (int)cudaStreamSynchronize(s->stream);
}

/* factor and solve in two halves: _start enqueues on the step's own stream and returns, _finish waits for it. Several
   steps (the members of an ensemble, each with its stream) then run their LUs and solves on the device at once. */
extern "C" int ofcuda_step_factor_start(ofcuda_step *s)
{
  OFC_SOLVER_TRY(ofc_solver.getrf(s->solver, s->n, s->n, s->dP, s->n, s->dwork, s->dpiv, s->dinfo));
  OFC_STEP_TRY(cudaMemcpyAsync(s->hinfo, s->dinfo, sizeof(int), cudaMemcpyDeviceToHost, s->stream));
  return 0;
}

extern "C" int ofcuda_step_factor_finish(ofcuda_step *s, int *singular)
{
  OFC_STEP_TRY(cudaStreamSynchronize(s->stream));
  if (*s->hinfo < 0) return OFC_STEP_ERR_CUSOLVER; /* an argument was wrong: a bug, not a property of P */
  *singular = *s->hinfo > 0;                       /* U(info, info) = 0 */
  return 0;
}

extern "C" int ofcuda_step_factor(ofcuda_step *s, int *singular)
{
  OFC_STEP_TRY(ofcuda_step_factor_start(s));
  return ofcuda_step_factor_finish(s, singular);
}

extern "C" int ofcuda_step_solve_start(ofcuda_step *s, const double *b)
{
  memcpy(s->hx, b, sizeof(double) * s->n);
  OFC_STEP_TRY(cudaMemcpyAsync(s->dx, s->hx, sizeof(double) * s->n, cudaMemcpyHostToDevice, s->stream));
  OFC_SOLVER_TRY(ofc_solver.getrs(s->solver, CUBLAS_OP_N, s->n, 1, s->dP, s->n, s->dpiv, s->dx, s->n, s->dinfo));
  OFC_STEP_TRY(cudaMemcpyAsync(s->hx, s->dx, sizeof(double) * s->n, cudaMemcpyDeviceToHost, s->stream));
  return 0;
}

extern "C" int ofcuda_step_solve_finish(ofcuda_step *s, double *x)
{
  OFC_STEP_TRY(cudaStreamSynchronize(s->stream));
  memcpy(x, s->hx, sizeof(double) * s->n);
  return 0;
}

extern "C" int ofcuda_step_solve(ofcuda_step *s, const double *b, double *x)
{
  OFC_STEP_TRY(ofcuda_step_solve_start(s, b));
  return ofcuda_step_solve_finish(s, x);
}

/* The assembly of ofcuda_step_assemble() run on the host through the same block and finish functions (the D sums in
   plain order instead of the device's tree), so that a machine without a GPU checks the kernels' arithmetic and
   indexing against the CPU Jacobian (tests/test_cuda.c -step_host) and runs the device step's path (-integ_jacobian_emulate). */
template <int DIM>
static void ofc_step_assemble_host(const ofc_step_params &p, const double *R, const double *F, const double *band, const double *dGR, double *P)
{
  for (int k = 0; k < p.N; k++)
    for (int i = 0; i < p.N; i++) ofc_step_block<DIM>(p, i, k, R, F, band, P);
  for (int i = 0; i < p.N; i++) {
    double D[DIM][DIM] = {}, Q[DIM][DIM];
    for (int j = 0; j < p.N && !p.local; j++) {
      if (j == i) continue;
      ofc_step_q<DIM>(p, &R[i * DIM], &R[j * DIM], &F[j * DIM], Q);
      for (int a = 0; a < DIM; a++)
        for (int b = 0; b < DIM; b++) D[a][b] += Q[a][b];
    }
    ofc_step_finish<DIM>(p, i, D, dGR, P);
  }
}

extern "C" int ofcuda_step_assemble_host(int N, int dim, const double *R, const double *F, const double *band, const double *dGR, const double G[9], double d, double mu0, int hydro, double shift, double *P)
{
  const ofc_step_params p = ofc_step_make_params(N, dim, G, d, mu0, hydro, shift);

  if ((dim != 2 && dim != 3) || N < 3 || (hydro != 0 && hydro != 1)) return OFC_STEP_ERR_ARG;
  if (dim == 2) ofc_step_assemble_host<2>(p, R, F, band, dGR, P);
  else ofc_step_assemble_host<3>(p, R, F, band, dGR, P);
  return 0;
}

/* ofcuda_step: the implicit step's linear algebra for one filament on the device (see ofcuda.h).
   A Rosenbrock step factors P = shift I - J once and solves with it once per stage, where J is the dense Jacobian
   of the autonomous system (V(R, tau), 1). On the host that is a dense assembly and a dense LU of order N dim + 1
   per step, ~20x the cost of the right-hand side at N = 256 (bench/RESULTS.md). Here P is assembled by two kernels
   and never leaves the device; per step the host sends R, the forces F and (dG/dt) R (O(N), computed on the host as
   for the CPU path), the banded force Jacobian is built by a kernel, and the stages either send one vector each way
   or stay on the device (ofcuda_step_stages). The solves go through cuSOLVER's LU or through
   an explicit inverse kept up to date by Newton-Schulz GEMMs (cuBLAS), whose stage solves are matrix-vector products:
   on a GPU both a getrf and a one-vector getrs of order 513 are latency-bound, a GEMM and a GEMV are not.
   cuSOLVER and cuBLAS are loaded with dlopen() on first use, so that a build with CUDA runs everywhere (the CPU path
   and the GPU velocity need only the CUDA runtime, linked statically) and the bundle for the device need not carry
   their 700 MB: ofcuda_step_create() fails with a message naming the library when one is missing.
   The same object runs on the host (ofcuda_step_create_host) with BLAS and LAPACK, so that the solver logic is tested
   without a GPU. */
#include "ofcuda.h"

#include <cuda_runtime.h>
#include <cublas_v2.h>
#include <cusolverDn.h>
#include <math.h>
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define OFC_STEP_ERR_LOAD     100001 /* cuSOLVER could not be loaded */
#define OFC_STEP_ERR_CUSOLVER 100002 /* a cuSOLVER call failed */
#define OFC_STEP_ERR_ARG      100003 /* bad dim, N, hydro or solver */
#define OFC_STEP_ERR_CUBLAS   100004 /* a cuBLAS call failed */
#define OFC_STEP_ERR_MEM      100005 /* a host allocation failed */

#define OFC_STEP_TRY(call) \
  do { \
    const int ofc_err_ = (int)(call); \
    if (ofc_err_) return ofc_err_; \
  } while (0)
#define OFC_SOLVER_TRY(call) \
  do { \
    if ((call) != CUSOLVER_STATUS_SUCCESS) return OFC_STEP_ERR_CUSOLVER; \
  } while (0)
#define OFC_BLAS_TRY(call) \
  do { \
    if ((call) != CUBLAS_STATUS_SUCCESS) return OFC_STEP_ERR_CUBLAS; \
  } while (0)

/* ------------------------------------------------------------------ cuSOLVER, loaded at run time */

typedef cusolverStatus_t (*ofc_create_t)(cusolverDnHandle_t *);
typedef cusolverStatus_t (*ofc_destroy_t)(cusolverDnHandle_t);
typedef cusolverStatus_t (*ofc_setstream_t)(cusolverDnHandle_t, cudaStream_t);
typedef cusolverStatus_t (*ofc_getrf_bs_t)(cusolverDnHandle_t, int, int, double *, int, int *);
typedef cusolverStatus_t (*ofc_getrf_t)(cusolverDnHandle_t, int, int, double *, int, double *, int *, int *);
typedef cusolverStatus_t (*ofc_getrs_t)(cusolverDnHandle_t, cublasOperation_t, int, int, const double *, int,
                                        const int *, double *, int, int *);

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

/* The first of $ENV, the loader's search path (libNAME.so.13, .12, .11, .so) and the toolkit's default place that
   dlopen() opens; NULL with the reason in why otherwise. */
static void *ofc_dlopen_first(const char *env, const char *name, const char *what, char *why, size_t len)
{
  const char *versions[] = {".so.13", ".so.12", ".so.11", ".so"};
  char        path[256];
  void       *h = NULL;

  if (getenv(env) && getenv(env)[0]) h = dlopen(getenv(env), RTLD_NOW | RTLD_LOCAL);
  for (unsigned i = 0; i < sizeof(versions) / sizeof(versions[0]) && !h; i++) {
    snprintf(path, sizeof(path), "lib%s%s", name, versions[i]);
    h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
  }
  for (unsigned i = 1; i < 3 && !h; i++) {
    snprintf(path, sizeof(path), "/usr/local/cuda/lib64/lib%s%s", name, versions[i]);
    h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
  }
  if (!h)
    snprintf(why, len, "%s not found (lib%s.so.12 from the CUDA toolkit; tried $%s, the loader path and "
             "/usr/local/cuda/lib64): %s", what, name, env, dlerror());
  return h;
}

/* A library's entries, loaded once: *tried and *ok record the outcome, why the reason of a failure (lacks, where the
   library opened but one of names[] is not in it); names[i] goes into *fns[i], a function pointer's storage. */
static int ofc_load_entries(int *tried, int *ok, char *why, size_t len, const char *env, const char *name,
                            const char *what, int count, const char *const names[], void **const fns[],
                            const char *lacks)
{
  void *h;

  if (*tried) return *ok ? 0 : OFC_STEP_ERR_LOAD;
  *tried = 1;
  if (!(h = ofc_dlopen_first(env, name, what, why, len))) return OFC_STEP_ERR_LOAD;
  for (int i = 0; i < count; i++)
    if (!(*fns[i] = dlsym(h, names[i]))) {
      snprintf(why, len, "%s", lacks);
      return OFC_STEP_ERR_LOAD;
    }
  *ok = 1;
  return 0;
}

static int ofc_load_cusolver(void)
{
  const char *const names[] = {"cusolverDnCreate",  "cusolverDnDestroy", "cusolverDnSetStream",
                               "cusolverDnDgetrf_bufferSize", "cusolverDnDgetrf", "cusolverDnDgetrs"};
  void **const      fns[]   = {(void **)&ofc_solver.create,   (void **)&ofc_solver.destroy,
                               (void **)&ofc_solver.setstream, (void **)&ofc_solver.getrf_bs,
                               (void **)&ofc_solver.getrf,    (void **)&ofc_solver.getrs};

  return ofc_load_entries(&ofc_solver.tried, &ofc_solver.ok, ofc_solver.why, sizeof(ofc_solver.why), "OFCUDA_CUSOLVER",
                          "cusolver", "cuSOLVER", 6, names, fns,
                          "cuSOLVER was loaded but lacks the dense LU entries (cusolverDnDgetrf/getrs)");
}

/* ------------------------------------------------------------------ cuBLAS, loaded at run time as cuSOLVER is */

typedef cublasStatus_t (*ofc_bcreate_t)(cublasHandle_t *);
typedef cublasStatus_t (*ofc_bdestroy_t)(cublasHandle_t);
typedef cublasStatus_t (*ofc_bsetstream_t)(cublasHandle_t, cudaStream_t);
typedef cublasStatus_t (*ofc_bsetpm_t)(cublasHandle_t, cublasPointerMode_t);
typedef cublasStatus_t (*ofc_dgemm_t)(cublasHandle_t, cublasOperation_t, cublasOperation_t, int, int, int,
                                      const double *, const double *, int, const double *, int, const double *,
                                      double *, int);
typedef cublasStatus_t (*ofc_dgemv_t)(cublasHandle_t, cublasOperation_t, int, int, const double *, const double *, int,
                                      const double *, int, const double *, double *, int);
typedef cublasStatus_t (*ofc_dnrm2_t)(cublasHandle_t, int, const double *, int, double *);

static struct {
  int              tried, ok;
  char             why[512];
  ofc_bcreate_t    create;
  ofc_bdestroy_t   destroy;
  ofc_bsetstream_t setstream;
  ofc_bsetpm_t     setpm;
  ofc_dgemm_t      gemm;
  ofc_dgemv_t      gemv;
  ofc_dnrm2_t      nrm2;
} ofc_blas;

static int ofc_load_cublas(void)
{
  const char *const names[] = {"cublasCreate_v2", "cublasDestroy_v2", "cublasSetStream_v2", "cublasSetPointerMode_v2",
                               "cublasDgemm_v2",  "cublasDgemv_v2",   "cublasDnrm2_v2"};
  void **const      fns[]   = {(void **)&ofc_blas.create, (void **)&ofc_blas.destroy, (void **)&ofc_blas.setstream,
                               (void **)&ofc_blas.setpm,  (void **)&ofc_blas.gemm,    (void **)&ofc_blas.gemv,
                               (void **)&ofc_blas.nrm2};

  return ofc_load_entries(&ofc_blas.tried, &ofc_blas.ok, ofc_blas.why, sizeof(ofc_blas.why), "OFCUDA_CUBLAS", "cublas",
                          "cuBLAS", 7, names, fns,
                          "cuBLAS was loaded but lacks cublasDgemm_v2, cublasDgemv_v2 or cublasDnrm2_v2");
}

/* BLAS and LAPACK (Fortran calling convention, 32-bit integers as in Debian's reference and OpenBLAS builds) for the
   object's host mode */
extern "C" {
void   dgemm_(const char *, const char *, const int *, const int *, const int *, const double *, const double *,
              const int *, const double *, const int *, const double *, double *, const int *);
void   dgemv_(const char *, const int *, const int *, const double *, const double *, const int *, const double *,
              const int *, const double *, double *, const int *);
double dnrm2_(const int *, const double *, const int *);
void   dgetrf_(const int *, const int *, double *, const int *, int *, int *);
void   dgetrs_(const char *, const int *, const int *, const double *, const int *, const int *, double *, const int *,
               int *);
}

extern "C" const char *ofcuda_step_error_string(int code)
{
  switch (code) {
  case OFC_STEP_ERR_LOAD:
    return ofc_solver.why[0] ? ofc_solver.why
           : ofc_blas.why[0] ? ofc_blas.why
                             : "cuSOLVER or cuBLAS could not be loaded";
  case OFC_STEP_ERR_CUBLAS:
    return "a cuBLAS call (GEMM, GEMV or norm of the inverse solver) failed";
  case OFC_STEP_ERR_MEM:
    return "ofcuda_step: out of host memory";
  case OFC_STEP_ERR_CUSOLVER:
    return "a cuSOLVER call (dense LU) failed";
  case OFC_STEP_ERR_ARG:
    return "ofcuda_step: dim must be 2 or 3, N >= 3, hydro 0 (RPY) or 1 (local drag), solver LU or INVERSE";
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
__host__ __device__ inline void ofc_step_rpy(const ofc_step_params &p, double R, double *A, double *C, double *dA,
                                             double *dC, double *iRout)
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
__host__ __device__ inline void ofc_step_q(const ofc_step_params &p, const double *Ri, const double *Rj,
                                           const double *Fj, double Q[DIM][DIM])
{
  double r[DIM], R2 = 0, rF = 0, A, C, dA, dC, iR;
  for (int c = 0; c < DIM; c++) {
    r[c] = Ri[c] - Rj[c];
    R2 += r[c] * r[c];
    rF += r[c] * Fj[c];
  }
  ofc_step_rpy(p, sqrt(R2), &A, &C, &dA, &dC, &iR);
  for (int a = 0; a < DIM; a++)
    for (int b = 0; b < DIM; b++)
      Q[a][b] = (dA * Fj[a] + dC * rF * r[a]) * r[b] * iR + C * (r[a] * Fj[b] + rF * (a == b));
}

/* Block (i, k) of P without its diagonal terms: -(sum_{j = k-2..k+2} M_ij (dF/dR)_jk - Q_ik), i.e. minus the
   off-diagonal part of J (M dF/dR, with dF/dR banded, and -(dM/dR) F). band: the CPU's band storage, block (j, k)
   at band[(5 j + k - j + 2) 9 + 3 r + c]. */
template <int DIM>
__host__ __device__ inline void ofc_step_block(const ofc_step_params &p, int i, int k, const double *R, const double *F,
                                               const double *band, double *P)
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
__host__ __device__ inline void ofc_step_finish(const ofc_step_params &p, int i, const double D[DIM][DIM],
                                                const double *dGR, double *P)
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

static ofc_step_params ofc_step_make_params(int N, int dim, const double G[9], double d, double mu0, int hydro,
                                            double shift)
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

/* ------------------------------------------------------------------ the force Jacobian's band

   dF/dR = -Hess(E) of the elastic energy, as src/filament.c's FilamentForceJacobianBand builds it (the same formulas:
   stretching ks (u u^T + (l - a)/l P_u) on each bond, and for each bending pair (p = b_{i-1}, q = b_i)
   d2E/dp2 = kb/lp^2 (u t^T + t u^T + s P_u), d2E/dpdq = -kb/(lp lq) P_u P_w), in the same band storage, block (j, k =
   j + o - 2) at band[(5 j + o) 9 + 3 r + c]. The host scatters each bond-space block into four bead blocks; here each
   bead gathers its five blocks (no atomics, one thread a bead), so the sums run in another order and the band agrees
   with the host's to rounding. On the device this spares the host's O(N) loop (~50 us at N = 256 on a VM core, more
   on a GPU machine's slower cores) and its copy (45 N doubles) every step. */

struct ofc_elastic {
  int    N, dim;
  double a, kb, ks; /* bond length, B / a, H / a */
};

/* unit vector and length of bond i, b_i = R_{i+1} - R_i (three components, the third 0 in the plane) */
__host__ __device__ static inline void ofc_band_bond(const ofc_elastic &e, const double *R, int i, double u[3],
                                                     double *l)
{
  double b[3] = {0, 0, 0};
  for (int c = 0; c < e.dim; c++) b[c] = R[(i + 1) * e.dim + c] - R[i * e.dim + c];
  *l = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
  for (int c = 0; c < 3; c++) u[c] = b[c] / *l;
}

/* the bending pair (p, p + 1)'s blocks: which 0 = d2E/dp2, 1 = d2E/dq2, 2 = d2E/dpdq (row p, column q) */
__host__ __device__ static inline void ofc_band_pair(const ofc_elastic &e, const double *R, int p, int which,
                                                     double Y[9])
{
  double up[3], uq[3], lp, lq, s = 0;
  ofc_band_bond(e, R, p, up, &lp);
  ofc_band_bond(e, R, p + 1, uq, &lq);
  for (int c = 0; c < 3; c++) s += up[c] * uq[c];
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++) {
      const double Pp = (r == c) - up[r] * up[c], Pq = (r == c) - uq[r] * uq[c];
      if (which == 0)
        Y[r * 3 + c] = e.kb / (lp * lp) * (up[r] * (uq[c] - s * up[c]) + (uq[r] - s * up[r]) * up[c] + s * Pp);
      else if (which == 1)
        Y[r * 3 + c] = e.kb / (lq * lq) * (uq[r] * (up[c] - s * uq[c]) + (up[r] - s * uq[r]) * uq[c] + s * Pq);
      else {
        double pq = 0;
        for (int k = 0; k < 3; k++) pq += ((r == k) - up[r] * up[k]) * ((k == c) - uq[k] * uq[c]);
        Y[r * 3 + c] = -e.kb / (lp * lq) * pq;
      }
    }
}

/* the bond-space Hessian block (i, ip), |i - ip| <= 1 */
__host__ __device__ static inline void ofc_band_hess(const ofc_elastic &e, const double *R, int i, int ip, double H[9])
{
  double Y[9];
  for (int q = 0; q < 9; q++) H[q] = 0;
  if (i == ip) {
    double u[3], l;
    ofc_band_bond(e, R, i, u, &l);
    for (int r = 0; r < 3; r++)
      for (int c = 0; c < 3; c++) H[r * 3 + c] = e.ks * (u[r] * u[c] + (l - e.a) / l * ((r == c) - u[r] * u[c]));
    if (i >= 1) {
      ofc_band_pair(e, R, i - 1, 1, Y);
      for (int q = 0; q < 9; q++) H[q] += Y[q];
    }
    if (i <= e.N - 3) {
      ofc_band_pair(e, R, i, 0, Y);
      for (int q = 0; q < 9; q++) H[q] += Y[q];
    }
  } else if (ip == i + 1)
    ofc_band_pair(e, R, i, 2, H);
  else {
    ofc_band_pair(e, R, ip, 2, Y);
    for (int r = 0; r < 3; r++)
      for (int c = 0; c < 3; c++) H[r * 3 + c] = Y[c * 3 + r];
  }
}

/* bead j's five blocks: block (j, k) = -sum over the bonds i at j and i' at k of sigma_j(i) sigma_k(i') H(i, i'),
   sigma_j(i) = +1 for bond j - 1 (b_{j-1} = R_j - R_{j-1}) and -1 for bond j */
__host__ __device__ static inline void ofc_band_bead(const ofc_elastic &e, const double *R, int j, double *band)
{
  for (int o = 0; o < 5; o++) {
    double    *blk = &band[(5 * (size_t)j + o) * 9];
    const int  k   = j + o - 2;
    for (int q = 0; q < 9; q++) blk[q] = 0;
    if (k < 0 || k >= e.N) continue;
    for (int bi = 0; bi < 2; bi++) {
      const int i = j - 1 + bi; /* bond j - 1 (sign +1), then bond j (-1) */
      if (i < 0 || i > e.N - 2) continue;
      for (int bk = 0; bk < 2; bk++) {
        const int ip = k - 1 + bk;
        double    H[9];
        if (ip < 0 || ip > e.N - 2 || ip - i > 1 || i - ip > 1) continue;
        ofc_band_hess(e, R, i, ip, H);
        const double sg = (bi ? -1.0 : 1.0) * (bk ? -1.0 : 1.0);
        for (int q = 0; q < 9; q++) blk[q] -= sg * H[q];
      }
    }
  }
}

__global__ void ofc_band_kernel(ofc_elastic e, const double *__restrict__ R, double *__restrict__ band)
{
  const int j = blockIdx.x * blockDim.x + threadIdx.x;
  if (j < e.N) ofc_band_bead(e, R, j, band);
}

/* ------------------------------------------------------------------ kernels */

#define OFC_STEP_BX 128 /* beads i per block of the block kernel (threads), one column bead k per grid row */
#define OFC_STEP_DT 128 /* threads of the diagonal kernel, one block per bead */

template <int DIM>
__global__ void ofc_step_blocks_kernel(ofc_step_params p, const double *__restrict__ R, const double *__restrict__ F,
                                       const double *__restrict__ band, double *__restrict__ P)
{
  const int i = blockIdx.x * OFC_STEP_BX + threadIdx.x, k = blockIdx.y;
  if (i < p.N) ofc_step_block<DIM>(p, i, k, R, F, band, P);
}

/* D_i = sum_j Q_ij over the threads, then a fixed-order tree in shared memory (the same sum on every run) */
template <int DIM>
__global__ void ofc_step_diag_kernel(ofc_step_params p, const double *__restrict__ R, const double *__restrict__ F,
                                     const double *__restrict__ dGR, double *__restrict__ P)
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

/* The assembly of ofcuda_step_assemble() run on the host through the same block and finish functions (the D sums in
   plain order instead of the device's tree), so that a machine without a GPU checks the kernels' arithmetic and
   indexing against the CPU Jacobian (tests/test_cuda.c -step_host) and runs the device step's path
   (-integ_jacobian_emulate): the assembly of the object's host mode. */
template <int DIM>
static void ofc_step_assemble_host(const ofc_step_params &p, const double *R, const double *F, const double *band,
                                   const double *dGR, double *P)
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


/* ------------------------------------------------------------------ the object */

#define OFC_EMAX      0.5   /* ||I - P X||_F from which X is rebuilt from an LU rather than updated */
#define OFC_ETRY      1e3   /* below it, ||E^2||_F is measured first: X is rebuilt only if that is >= OFC_EMAX too */
#define OFC_MAXCORR   16    /* corrections a solve may take before it falls back to the LU */
#define OFC_TOL       1e-14 /* the backward error an inverse-solver solve must reach */
#define OFC_NS_MAX    3     /* Newton-Schulz updates a factor may make */
#define OFC_NS_TARGET 1e-8  /* the bound on ||I - P X||_F at which a factor stops updating */
#define OFC_STAGES_MAX 8    /* stages of a resident step (ofcuda_step_stages): Rodas5P's */
#define OFC_STAGE_KMAX 4    /* corrections a resident solve plans at most */
#define OFC_STAGE_CALM 16   /* resident steps that needed fewer corrections before the plan is lowered by one */
/* the resident step's vectors of n: Y, then U, B (OFC_STAGES_MAX each) and the residuals R (OFC_STAGES_MAX x
   (OFC_STAGE_KMAX + 1)), contiguous from U on so that one launch takes all their norms (X0 is in the parameter
   block) */
#define OFC_STAGE_NORMS (2 * OFC_STAGES_MAX + OFC_STAGES_MAX * (OFC_STAGE_KMAX + 1))
#define OFC_STAGE_VECS  (1 + OFC_STAGE_NORMS)
/* A resident step's varying inputs are one parameter block, so that the same enqueued sequence (or its captured graph)
   serves every step: X0 (n), a (row-major, OFC_STAGES_MAX^2), C / h (the same), m (OFC_STAGES_MAX), the flow gradient
   at each stage's time (9 each) */
#define OFC_PAR_A(n)    ((size_t)(n))
#define OFC_PAR_C(n)    (OFC_PAR_A(n) + OFC_STAGES_MAX * OFC_STAGES_MAX)
#define OFC_PAR_M(n)    (OFC_PAR_C(n) + OFC_STAGES_MAX * OFC_STAGES_MAX)
#define OFC_PAR_G(n)    (OFC_PAR_M(n) + OFC_STAGES_MAX)
#define OFC_PAR_SIZE(n) (OFC_PAR_G(n) + 9 * OFC_STAGES_MAX)

#define OFC_SUMSQ_THREADS 256

/* out[b] = sum of squares of the b-th vector of n at V, one block each */
__global__ void ofc_sumsq_kernel(int n, const double *V, double *out)
{
  __shared__ double red[OFC_SUMSQ_THREADS];
  const double     *v   = V + (size_t)blockIdx.x * n;
  double            sum = 0;
  for (int i = threadIdx.x; i < n; i += blockDim.x) sum += v[i] * v[i];
  red[threadIdx.x] = sum;
  __syncthreads();
  for (int w = blockDim.x / 2; w > 0; w >>= 1) {
    if (threadIdx.x < w) red[threadIdx.x] += red[threadIdx.x + w];
    __syncthreads();
  }
  if (!threadIdx.x) out[blockIdx.x] = red[0];
}

__global__ void ofc_identity_kernel(int n, double *A)
{
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n) A[(size_t)i * n + i] = 1;
}

struct ofcuda_step {
  int                N, dim, n; /* n = N dim + 1: the order of P */
  int                host;      /* every array on the host: BLAS and LAPACK instead of cuBLAS and cuSOLVER */
  int                solver;    /* OFCUDA_STEP_LU or OFCUDA_STEP_INVERSE */
  cudaStream_t       stream;
  cusolverDnHandle_t cus;
  cublasHandle_t     blas;
  double            *dP, *dLU, *dX, *dT, *dE, *dS; /* P; its LU; the inverse X and a second buffer; E = I - P X; E^2 */
  double            *dwork, *din, *db, *dr; /* getrf workspace; the assembly's inputs; a solve's b and residual */
  double            *dx;                    /* a solve's x, then the norms of its residuals (n + OFC_MAXCORR + 2) */
  double            *dq;                    /* ||E||_F and ||P||_F */
  double            *hin, *hx, *hq;         /* pinned staging for din, dx and dq */
  int               *dpiv, *dinfo, *hinfo;
  int                lwork;
  /* the inverse solver's state */
  int               have_inv; /* dX approximates the inverse of the P before the last assembly */
  int               use_lu;   /* solves of this P go through dLU (X was unusable) */
  int               lu_valid; /* dLU holds the LU of the current P */
  int               ncorr;    /* corrections the next solve plans */
  int               done;     /* corrections the running solve has made */
  int               ns_max;   /* Newton-Schulz updates a factor may make: OFC_NS_MAX, or $OFCUDA_NS_MAX (benchmarks) */
  double            pnorm, bnorm;
  double            shift;     /* of the assembled P */
  int               factored;  /* the assembled P has been factored (a second factor of it reuses the first) */
  int               fsingular; /* what that factor found */
  int               fskip;     /* the running factor reuses the first */
  double           *dst, *hst; /* the resident step's vectors and squared norms; pinned staging for its X0 and out */
  ofc_elastic       el;        /* set_elastic: the band is built here when assemble gets none */
  int               el_set;
  int               kplan;     /* corrections each resident solve plans (the stage-by-stage solves plan ncorr) */
  double           *dpar, *hpar; /* the resident step's parameter block (see below), and its pinned staging */
  ofcuda_ctx       *vel;         /* the velocity the resident stages call themselves (ofcuda_step_set_velocity) */
  double            va, vd, vB, vH, vmu0;
  int               vhydro, graph_on;
  int (*grad)(void *, double, double[9]);
  void             *gctx;
  cudaGraphExec_t   gexec[OFC_STAGE_KMAX + 1]; /* the captured sequences, by planned corrections, for gns stages */
  int               gns;
  int               calm;      /* resident steps in a row that needed fewer corrections than planned */
  ofcuda_step_stats st;
  /* the block tangent (ofcuda_step_block_*): directions T, stage argument Y (n x bk each), stage tangents U
     (bstages n x bk), the step matrix W factored (its own copy and pivots), a kept matrix K, host staging */
  double           *dBT, *dBY, *dBU, *dBW, *dBK, *hB;
  int              *dBpiv;
  int               bk, bstages;
};

static size_t ofc_step_in_size(int N, int dim) { return (size_t)3 * N * dim + (size_t)45 * N; }

/* --- the few operations the solvers need, on the device (cuBLAS, cuSOLVER, the stream) or on the host (BLAS,
   LAPACK); every matrix is n x n with leading dimension n */

static int ofc_alloc(ofcuda_step *s, double **p, size_t count)
{
  if (s->host) return (*p = (double *)calloc(count ? count : 1, sizeof(double))) ? 0 : OFC_STEP_ERR_MEM;
  return (int)cudaMalloc(p, sizeof(double) * (count ? count : 1));
}

static void ofc_free(ofcuda_step *s, void *p)
{
  if (s->host)
    free(p);
  else
    cudaFree(p);
}

/* C = alpha A B + beta C */
static int ofc_gemm(ofcuda_step *s, double alpha, const double *A, const double *B, double beta, double *C)
{
  if (s->host)
    dgemm_("N", "N", &s->n, &s->n, &s->n, &alpha, A, &s->n, B, &s->n, &beta, C, &s->n);
  else
    OFC_BLAS_TRY(
        ofc_blas.gemm(s->blas, CUBLAS_OP_N, CUBLAS_OP_N, s->n, s->n, s->n, &alpha, A, s->n, B, s->n, &beta, C, s->n));
  return 0;
}

/* y = alpha A x + beta y */
static int ofc_gemv(ofcuda_step *s, double alpha, const double *A, const double *x, double beta, double *y)
{
  const int one = 1;
  if (s->host)
    dgemv_("N", &s->n, &s->n, &alpha, A, &s->n, x, &one, &beta, y, &one);
  else
    OFC_BLAS_TRY(ofc_blas.gemv(s->blas, CUBLAS_OP_N, s->n, s->n, &alpha, A, s->n, x, 1, &beta, y, 1));
  return 0;
}

/* *res = ||x||_2 of count entries; res is where the object keeps its results (device memory on the device) */
static int ofc_nrm2(ofcuda_step *s, int count, const double *x, double *res)
{
  const int one = 1;
  if (s->host)
    *res = dnrm2_(&count, x, &one);
  else {
    OFC_BLAS_TRY(ofc_blas.setpm(s->blas, CUBLAS_POINTER_MODE_DEVICE));
    OFC_BLAS_TRY(ofc_blas.nrm2(s->blas, count, x, 1, res));
    OFC_BLAS_TRY(ofc_blas.setpm(s->blas, CUBLAS_POINTER_MODE_HOST));
  }
  return 0;
}

static int ofc_copy(ofcuda_step *s, double *dst, const double *src, size_t count)
{
  if (s->host)
    memcpy(dst, src, sizeof(double) * count);
  else
    OFC_STEP_TRY(cudaMemcpyAsync(dst, src, sizeof(double) * count, cudaMemcpyDeviceToDevice, s->stream));
  return 0;
}

static int ofc_identity(ofcuda_step *s, double *A)
{
  if (s->host) {
    memset(A, 0, sizeof(double) * s->n * s->n);
    for (int i = 0; i < s->n; i++) A[(size_t)i * s->n + i] = 1;
  } else {
    OFC_STEP_TRY(cudaMemsetAsync(A, 0, sizeof(double) * s->n * s->n, s->stream));
    ofc_identity_kernel<<<(s->n + 255) / 256, 256, 0, s->stream>>>(s->n, A);
    OFC_STEP_TRY(cudaGetLastError());
  }
  return 0;
}

static int ofc_wait(ofcuda_step *s) { return s->host ? 0 : (int)cudaStreamSynchronize(s->stream); }

/* LU of A in place, info to s->hinfo once waited for */
static int ofc_getrf(ofcuda_step *s, double *A)
{
  if (s->host)
    dgetrf_(&s->n, &s->n, A, &s->n, s->dpiv, s->hinfo);
  else {
    OFC_SOLVER_TRY(ofc_solver.getrf(s->cus, s->n, s->n, A, s->n, s->dwork, s->dpiv, s->dinfo));
    OFC_STEP_TRY(cudaMemcpyAsync(s->hinfo, s->dinfo, sizeof(int), cudaMemcpyDeviceToHost, s->stream));
  }
  return 0;
}

/* B = A^{-1} B for nrhs columns, A factored by ofc_getrf */
static int ofc_getrs(ofcuda_step *s, const double *A, int nrhs, double *B)
{
  int info;
  if (s->host)
    dgetrs_("N", &s->n, &nrhs, A, &s->n, s->dpiv, B, &s->n, &info);
  else
    OFC_SOLVER_TRY(ofc_solver.getrs(s->cus, CUBLAS_OP_N, s->n, nrhs, A, s->n, s->dpiv, B, s->n, s->dinfo));
  return 0;
}

/* --- create and destroy */

static int ofc_step_alloc(ofcuda_step *s)
{
  const size_t nn = (size_t)s->n * s->n;
  OFC_STEP_TRY(ofc_alloc(s, &s->dP, nn));
  OFC_STEP_TRY(ofc_alloc(s, &s->dLU, nn));
  OFC_STEP_TRY(ofc_alloc(s, &s->dX, nn));
  OFC_STEP_TRY(ofc_alloc(s, &s->dT, nn));
  OFC_STEP_TRY(ofc_alloc(s, &s->dE, nn));
  OFC_STEP_TRY(ofc_alloc(s, &s->dS, nn));
  OFC_STEP_TRY(ofc_alloc(s, &s->din, ofc_step_in_size(s->N, s->dim)));
  OFC_STEP_TRY(ofc_alloc(s, &s->db, s->n));
  OFC_STEP_TRY(ofc_alloc(s, &s->dr, s->n));
  OFC_STEP_TRY(ofc_alloc(s, &s->dx, s->n + OFC_MAXCORR + 2));
  OFC_STEP_TRY(ofc_alloc(s, &s->dq, 2));
  OFC_STEP_TRY(ofc_alloc(s, &s->dst, (size_t)OFC_STAGE_VECS * s->n + OFC_STAGE_NORMS));
  OFC_STEP_TRY(ofc_alloc(s, &s->dpar, OFC_PAR_SIZE(s->n)));
  if (s->host) {
    if (!(s->dpiv = (int *)calloc(s->n, sizeof(int))) || !(s->hinfo = (int *)calloc(1, sizeof(int))))
      return OFC_STEP_ERR_MEM;
    s->hin = s->din; /* no staging on the host */
    s->hx  = s->dx;
    s->hq  = s->dq;
    return 0;
  }
  OFC_STEP_TRY(cudaMalloc(&s->dpiv, sizeof(int) * s->n));
  OFC_STEP_TRY(cudaMalloc(&s->dinfo, sizeof(int)));
  OFC_STEP_TRY(cudaMallocHost(&s->hin, sizeof(double) * ofc_step_in_size(s->N, s->dim)));
  OFC_STEP_TRY(cudaMallocHost(&s->hx, sizeof(double) * (s->n + OFC_MAXCORR + 2)));
  OFC_STEP_TRY(cudaMallocHost(&s->hq, sizeof(double) * 2));
  OFC_STEP_TRY(cudaMallocHost(&s->hst, sizeof(double) * (2 * s->n + OFC_STAGE_NORMS)));
  OFC_STEP_TRY(cudaMallocHost(&s->hpar, sizeof(double) * OFC_PAR_SIZE(s->n)));
  OFC_STEP_TRY(cudaMemset(s->dst, 0, sizeof(double) * ((size_t)OFC_STAGE_VECS * s->n + OFC_STAGE_NORMS)));
  OFC_STEP_TRY(cudaMallocHost(&s->hinfo, sizeof(int)));
  OFC_SOLVER_TRY(ofc_solver.getrf_bs(s->cus, s->n, s->n, s->dP, s->n, &s->lwork));
  OFC_STEP_TRY(cudaMalloc(&s->dwork, sizeof(double) * (s->lwork > 0 ? s->lwork : 1)));
  return 0;
}

static int ofc_step_new(int N, int dim, int host, ofcuda_step **out)
{
  ofcuda_step *s;

  *out = NULL;
  if ((dim != 2 && dim != 3) || N < 3) return OFC_STEP_ERR_ARG;
  if (!host) {
    OFC_STEP_TRY(ofc_load_cusolver());
    OFC_STEP_TRY(ofc_load_cublas());
  }
  s = (ofcuda_step *)calloc(1, sizeof(*s));
  if (!s) return OFC_STEP_ERR_MEM;
  s->N      = N;
  s->dim    = dim;
  s->n      = N * dim + 1;
  s->host   = host;
  s->solver = OFCUDA_STEP_LU;
  s->ns_max = getenv("OFCUDA_NS_MAX") ? atoi(getenv("OFCUDA_NS_MAX")) : OFC_NS_MAX;
  if (s->ns_max < 1 || s->ns_max > 8) s->ns_max = OFC_NS_MAX;
  *out = s; /* from here on ofcuda_step_destroy() frees whatever was allocated */
  if (!host) {
    OFC_STEP_TRY(cudaStreamCreateWithFlags(&s->stream, cudaStreamNonBlocking));
    OFC_SOLVER_TRY(ofc_solver.create(&s->cus));
    OFC_SOLVER_TRY(ofc_solver.setstream(s->cus, s->stream));
    OFC_BLAS_TRY(ofc_blas.create(&s->blas));
    OFC_BLAS_TRY(ofc_blas.setstream(s->blas, s->stream));
  }
  return ofc_step_alloc(s);
}

extern "C" int ofcuda_step_create(int N, int dim, ofcuda_step **s) { return ofc_step_new(N, dim, 0, s); }
extern "C" int ofcuda_step_create_host(int N, int dim, ofcuda_step **s) { return ofc_step_new(N, dim, 1, s); }

static void ofc_graphs_clear(ofcuda_step *s);

extern "C" int ofcuda_step_destroy(ofcuda_step *s)
{
  if (!s) return 0;
  ofc_free(s, s->dP);
  ofc_free(s, s->dLU);
  ofc_free(s, s->dX);
  ofc_free(s, s->dT);
  ofc_free(s, s->dE);
  ofc_free(s, s->dS);
  ofc_free(s, s->din);
  ofc_free(s, s->db);
  ofc_free(s, s->dr);
  ofc_free(s, s->dx);
  ofc_free(s, s->dq);
  ofc_free(s, s->dst);
  ofc_free(s, s->dpar);
  ofc_free(s, s->dBT);
  ofc_free(s, s->dBY);
  ofc_free(s, s->dBU);
  ofc_free(s, s->dBW);
  ofc_free(s, s->dBK);
  if (s->host) {
    free(s->dBpiv);
    free(s->dpiv);
    free(s->hinfo);
    free(s);
    return 0;
  }
  if (s->cus) ofc_solver.destroy(s->cus);
  if (s->blas) ofc_blas.destroy(s->blas);
  cudaFree(s->dwork);
  cudaFree(s->dBpiv);
  cudaFreeHost(s->hB);
  cudaFree(s->dpiv);
  cudaFree(s->dinfo);
  cudaFreeHost(s->hin);
  cudaFreeHost(s->hx);
  cudaFreeHost(s->hq);
  cudaFreeHost(s->hst);
  cudaFreeHost(s->hpar);
  ofc_graphs_clear(s);
  cudaFreeHost(s->hinfo);
  if (s->stream) cudaStreamDestroy(s->stream);
  free(s);
  return (int)cudaGetLastError();
}

extern "C" int ofcuda_step_set_solver(ofcuda_step *s, int solver)
{
  if (solver != OFCUDA_STEP_LU && solver != OFCUDA_STEP_INVERSE) return OFC_STEP_ERR_ARG;
  s->solver   = solver;
  s->have_inv = 0;
  s->ncorr    = 0;
  s->kplan    = 0;
  s->calm     = 0;
  s->factored = 0;
  memset(&s->st, 0, sizeof(s->st));
  return 0;
}

extern "C" int ofcuda_step_get_stats(ofcuda_step *s, ofcuda_step_stats *st)
{
  *st = s->st;
  return 0;
}

/* --- assembly */

extern "C" int ofcuda_step_assemble(ofcuda_step *s, const double *R, const double *F, const double *band,
                                    const double *dGR, const double G[9], double d, double mu0, int hydro, double shift)
{
  const int             N = s->N, nd = N * s->dim;
  const ofc_step_params p = ofc_step_make_params(N, s->dim, G, d, mu0, hydro, shift);
  const size_t          nin = ofc_step_in_size(N, s->dim);
  double               *dR = s->din, *dF = dR + nd, *dGRd = dF + nd, *dband = dGRd + nd;
  const dim3            grid((N + OFC_STEP_BX - 1) / OFC_STEP_BX, N);

  if ((hydro != 0 && hydro != 1) || (!band && !s->el_set)) return OFC_STEP_ERR_ARG;
  s->lu_valid = 0;
  s->factored = 0;
  s->shift    = shift;
  if (s->host) {
    if (!band) { /* built here, by the device kernel's per-bead code */
      for (int j = 0; j < N; j++) ofc_band_bead(s->el, R, j, dband);
      band = dband;
    }
    if (s->dim == 2)
      ofc_step_assemble_host<2>(p, R, F, band, dGR, s->dP);
    else
      ofc_step_assemble_host<3>(p, R, F, band, dGR, s->dP);
    return 0;
  }
  OFC_STEP_TRY(cudaStreamSynchronize(s->stream)); /* the staging buffer may still feed the previous copy */
  memcpy(s->hin, R, sizeof(double) * nd);
  memcpy(s->hin + nd, F, sizeof(double) * nd);
  memcpy(s->hin + 2 * nd, dGR, sizeof(double) * nd);
  if (band) memcpy(s->hin + 3 * nd, band, sizeof(double) * 45 * N);
  OFC_STEP_TRY(cudaMemcpyAsync(s->din, s->hin, sizeof(double) * (band ? nin : 3 * (size_t)nd), cudaMemcpyHostToDevice,
                               s->stream));
  if (!band) {
    ofc_band_kernel<<<(N + 127) / 128, 128, 0, s->stream>>>(s->el, dR, dband);
    OFC_STEP_TRY(cudaGetLastError());
  }
  if (s->dim == 2) {
    ofc_step_blocks_kernel<2><<<grid, OFC_STEP_BX, 0, s->stream>>>(p, dR, dF, dband, s->dP);
    ofc_step_diag_kernel<2><<<N, OFC_STEP_DT, 0, s->stream>>>(p, dR, dF, dGRd, s->dP);
  } else {
    ofc_step_blocks_kernel<3><<<grid, OFC_STEP_BX, 0, s->stream>>>(p, dR, dF, dband, s->dP);
    ofc_step_diag_kernel<3><<<N, OFC_STEP_DT, 0, s->stream>>>(p, dR, dF, dGRd, s->dP);
  }
  return (int)cudaGetLastError();
}

extern "C" int ofcuda_step_set_elastic(ofcuda_step *s, double a, double B, double H)
{
  if (!(a > 0)) return OFC_STEP_ERR_ARG;
  s->el.N   = s->N;
  s->el.dim = s->dim;
  s->el.a   = a;
  s->el.kb  = B / a;
  s->el.ks  = H / a;
  s->el_set = 1;
  return 0;
}

extern "C" int ofcuda_step_get_matrix(ofcuda_step *s, double *P)
{
  if (s->host) {
    memcpy(P, s->dP, sizeof(double) * s->n * s->n);
    return 0;
  }
  OFC_STEP_TRY(cudaMemcpyAsync(P, s->dP, sizeof(double) * s->n * s->n, cudaMemcpyDeviceToHost, s->stream));
  return (int)cudaStreamSynchronize(s->stream);
}

/* --- factor. LU: getrf of a copy of P (P stays for the inverse solver's residuals). INVERSE: _start enqueues
   E = I - P X and the norms of E and P; _finish reads them and either updates X <- X + X E (Newton-Schulz: the new
   residual is E^2, so ||E^2||_F <= ||E||_F^2) or rebuilds X = P^{-1} from an LU when ||E||_F >= OFC_EMAX (the first
   step, a jump in the step size, or a rejected step). _start of several steps, each on its own stream, overlaps. */

static int ofc_lu_start(ofcuda_step *s)
{
  OFC_STEP_TRY(ofc_copy(s, s->dLU, s->dP, (size_t)s->n * s->n));
  return ofc_getrf(s, s->dLU);
}

static int ofc_lu_finish(ofcuda_step *s, int *singular)
{
  OFC_STEP_TRY(ofc_wait(s));
  if (*s->hinfo < 0) return OFC_STEP_ERR_CUSOLVER; /* an argument was wrong: a bug, not a property of P */
  *singular   = *s->hinfo > 0;                     /* U(info, info) = 0 */
  s->lu_valid = !*singular;
  return 0;
}

/* X = P^{-1} from an LU, and E = I - P X with its norm: the rounding level that the updates start from */
static int ofc_inverse_fresh(ofcuda_step *s, int *singular)
{
  OFC_STEP_TRY(ofc_lu_start(s));
  OFC_STEP_TRY(ofc_lu_finish(s, singular));
  s->st.fresh++;
  if (*singular) return 0;
  OFC_STEP_TRY(ofc_identity(s, s->dX));
  OFC_STEP_TRY(ofc_getrs(s, s->dLU, s->n, s->dX));
  OFC_STEP_TRY(ofc_identity(s, s->dE));
  OFC_STEP_TRY(ofc_gemm(s, -1, s->dP, s->dX, 1, s->dE));
  OFC_STEP_TRY(ofc_nrm2(s, s->n * s->n, s->dE, &s->dq[0]));
  if (!s->host) OFC_STEP_TRY(cudaMemcpyAsync(s->hq, s->dq, sizeof(double), cudaMemcpyDeviceToHost, s->stream));
  OFC_STEP_TRY(ofc_wait(s));
  s->have_inv = 1;
  return 0;
}

/* X <- X + X E (the residual becomes E^2), through a copy of the old X: X stays at its address, which the resident
   stages' graphs hold */
static int ofc_update(ofcuda_step *s)
{
  OFC_STEP_TRY(ofc_copy(s, s->dT, s->dX, (size_t)s->n * s->n));
  OFC_STEP_TRY(ofc_gemm(s, 1, s->dT, s->dE, 1, s->dX));
  s->st.updates++;
  return 0;
}

extern "C" int ofcuda_step_factor_start(ofcuda_step *s)
{
  if (s->factored) { /* this P's factor is done: the resident stages made it and then handed the step back */
    s->fskip = 1;
    return 0;
  }
  s->st.factors++;
  if (s->solver == OFCUDA_STEP_LU) return ofc_lu_start(s);
  if (s->have_inv) {
    OFC_STEP_TRY(ofc_identity(s, s->dE));
    OFC_STEP_TRY(ofc_gemm(s, -1, s->dP, s->dX, 1, s->dE));
    OFC_STEP_TRY(ofc_nrm2(s, s->n * s->n, s->dE, &s->dq[0]));
  }
  OFC_STEP_TRY(ofc_nrm2(s, s->n * s->n, s->dP, &s->dq[1]));
  if (!s->host) OFC_STEP_TRY(cudaMemcpyAsync(s->hq, s->dq, sizeof(double) * 2, cudaMemcpyDeviceToHost, s->stream));
  return 0;
}

static int ofc_factor_finish(ofcuda_step *s, int *singular);

extern "C" int ofcuda_step_factor_finish(ofcuda_step *s, int *singular)
{
  if (s->fskip) {
    s->fskip  = 0;
    *singular = s->fsingular;
    return 0;
  }
  OFC_STEP_TRY(ofc_factor_finish(s, singular));
  s->factored  = 1;
  s->fsingular = *singular;
  return 0;
}

static int ofc_factor_finish(ofcuda_step *s, int *singular)
{
  double e;

  *singular = 0;
  if (s->solver == OFCUDA_STEP_LU) return ofc_lu_finish(s, singular);
  OFC_STEP_TRY(ofc_wait(s));
  s->pnorm  = s->hq[1];
  s->use_lu = 0;
  e         = s->have_inv ? s->hq[0] : INFINITY;
  if (e >= OFC_EMAX && e < OFC_ETRY) {
    /* ||E||_F bounds the spectral radius loosely (by up to sqrt(n)); the updated X's residual is E^2, so measure
       that (a GEMM and a wait, against ~2 ms for an LU and an inverse) and keep the update if it is small enough */
    double e2;
    OFC_STEP_TRY(ofc_gemm(s, 1, s->dE, s->dE, 0, s->dS));
    OFC_STEP_TRY(ofc_nrm2(s, s->n * s->n, s->dS, &s->dq[0]));
    if (!s->host) OFC_STEP_TRY(cudaMemcpyAsync(s->hq, s->dq, sizeof(double), cudaMemcpyDeviceToHost, s->stream));
    OFC_STEP_TRY(ofc_wait(s));
    e2 = s->hq[0];
    if (e > s->st.emax) s->st.emax = e;
    if (e2 < OFC_EMAX) {
      double *t;
      OFC_STEP_TRY(ofc_update(s));
      t     = s->dE;
      s->dE = s->dS;
      s->dS = t;
      e     = e2;
      s->st.rescued++;
    } else
      e = INFINITY;
  }
  if (!(e < OFC_EMAX)) {
    OFC_STEP_TRY(ofc_inverse_fresh(s, singular));
    if (*singular) {
      s->have_inv = 0;
      return 0;
    }
    e = s->hq[0];
    if (!(e < OFC_EMAX)) { /* P so ill-conditioned that its computed inverse is not one: the LU serves this step */
      s->use_lu   = 1;
      s->have_inv = 0;
      return 0;
    }
    s->ncorr = 0;
  }
  if (e > s->st.emax) s->st.emax = e;
  /* X <- X + X E, through the second buffer; while the bound e^(2^k) on the residual is above OFC_NS_TARGET, square
     E (the new residual) and update again: a GEMM each, against a correction per stage solve (eight a step) */
  for (int k = 0; k < s->ns_max && e > 0; k++) {
    if (k) {
      double *t;
      OFC_STEP_TRY(ofc_gemm(s, 1, s->dE, s->dE, 0, s->dS));
      t     = s->dE;
      s->dE = s->dS;
      s->dS = t;
    }
    OFC_STEP_TRY(ofc_update(s));
    e *= e;
    if (e <= OFC_NS_TARGET) break;
  }
  return 0;
}

extern "C" int ofcuda_step_factor(ofcuda_step *s, int *singular)
{
  OFC_STEP_TRY(ofcuda_step_factor_start(s));
  return ofcuda_step_factor_finish(s, singular);
}

/* --- solve. LU: getrs. INVERSE: x = X b and the planned corrections, then the final residual r = b - P x, all
   enqueued at once, with the norm of every residual written after x; _finish checks the last one against
   OFC_TOL (||P||_F ||x|| + ||b||) and, if it is too large, corrects on (one wait each) up to OFC_MAXCORR, then
   falls back to the LU. The next solve plans as many corrections as the first residual that passed needed. */

static int ofc_residual(ofcuda_step *s, int k) /* r = b - P x and its norm into dx[n + k] */
{
  OFC_STEP_TRY(ofc_copy(s, s->dr, s->db, s->n));
  OFC_STEP_TRY(ofc_gemv(s, -1, s->dP, s->dx, 1, s->dr));
  return ofc_nrm2(s, s->n, s->dr, &s->dx[s->n + k]);
}

static int ofc_fetch(ofcuda_step *s, int count) /* x and the norms after it to the host */
{
  if (!s->host) OFC_STEP_TRY(cudaMemcpyAsync(s->hx, s->dx, sizeof(double) * count, cudaMemcpyDeviceToHost, s->stream));
  return 0;
}

extern "C" int ofcuda_step_solve_start(ofcuda_step *s, const double *b)
{
  double bb = 0;

  s->st.solves++;
  if (s->host)
    memcpy(s->db, b, sizeof(double) * s->n);
  else {
    memcpy(s->hx, b, sizeof(double) * s->n);
    OFC_STEP_TRY(cudaMemcpyAsync(s->db, s->hx, sizeof(double) * s->n, cudaMemcpyHostToDevice, s->stream));
  }
  if (s->solver == OFCUDA_STEP_LU || s->use_lu) {
    OFC_STEP_TRY(ofc_copy(s, s->dx, s->db, s->n));
    OFC_STEP_TRY(ofc_getrs(s, s->dLU, 1, s->dx));
    if (s->use_lu) s->st.fallbacks++;
    return ofc_fetch(s, s->n);
  }
  for (int i = 0; i < s->n; i++) bb += b[i] * b[i];
  s->bnorm = sqrt(bb);
  s->done  = s->ncorr;
  OFC_STEP_TRY(ofc_gemv(s, 1, s->dX, s->db, 0, s->dx));
  for (int k = 0; k < s->ncorr; k++) {
    OFC_STEP_TRY(ofc_residual(s, k));
    OFC_STEP_TRY(ofc_gemv(s, 1, s->dX, s->dr, 1, s->dx));
  }
  OFC_STEP_TRY(ofc_residual(s, s->ncorr));
  return ofc_fetch(s, s->n + s->ncorr + 1);
}

/* ||P||_F ||x|| + ||b|| for the x on the host: the scale of a solve's backward error */
static double ofc_scale(const ofcuda_step *s)
{
  double xx = 0;
  for (int i = 0; i < s->n; i++) xx += s->hx[i] * s->hx[i];
  return s->pnorm * sqrt(xx) + s->bnorm;
}

extern "C" int ofcuda_step_solve_finish(ofcuda_step *s, double *x)
{
  OFC_STEP_TRY(ofc_wait(s));
  if (s->solver == OFCUDA_STEP_INVERSE && !s->use_lu) {
    const double bound = OFC_TOL * ofc_scale(s);
    int          k = s->done, first = -1;
    double       res = s->hx[s->n + k];

    for (int j = 0; j <= k && first < 0; j++)
      if (s->hx[s->n + j] <= bound) first = j;
    while (!(res <= OFC_TOL * ofc_scale(s)) && k < OFC_MAXCORR) { /* NaN corrects on */
      OFC_STEP_TRY(ofc_gemv(s, 1, s->dX, s->dr, 1, s->dx));
      OFC_STEP_TRY(ofc_residual(s, k + 1));
      OFC_STEP_TRY(ofc_fetch(s, s->n + k + 2));
      OFC_STEP_TRY(ofc_wait(s));
      k++;
      res = s->hx[s->n + k];
      s->st.late++;
    }
    s->st.corrections += k;
    if (res <= OFC_TOL * ofc_scale(s)) {
      const double be = res / ofc_scale(s);
      if (be > s->st.bemax) s->st.bemax = be;
      s->ncorr = first >= 0 ? first : k;
    } else { /* X does not converge on this b: the LU for the rest of this P, a new X at the next factor */
      int singular;
      s->have_inv = 0;
      s->use_lu   = 1;
      s->ncorr    = 0;
      if (!s->lu_valid) {
        OFC_STEP_TRY(ofc_lu_start(s));
        OFC_STEP_TRY(ofc_lu_finish(s, &singular));
        if (singular) return OFC_STEP_ERR_CUSOLVER;
      }
      OFC_STEP_TRY(ofc_copy(s, s->dx, s->db, s->n));
      OFC_STEP_TRY(ofc_getrs(s, s->dLU, 1, s->dx));
      OFC_STEP_TRY(ofc_fetch(s, s->n));
      OFC_STEP_TRY(ofc_wait(s));
      s->st.fallbacks++;
    }
  }
  memcpy(x, s->hx, sizeof(double) * s->n);
  return 0;
}

extern "C" int ofcuda_step_solve(ofcuda_step *s, const double *b, double *x)
{
  OFC_STEP_TRY(ofcuda_step_solve_start(s, b));
  return ofcuda_step_solve_finish(s, x);
}

/* --- the resident stages (ofcuda_step_stages in ofcuda.h) */

/* out = base + sum_{j<k} w_j U_j as ofc_combine_kernel, the weights read from device memory */
__global__ void ofc_combine_dev_kernel(int n, const double *base, int tail_one, const double *U, int k,
                                       const double *w, double *out)
{
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  double v = tail_one && i == n - 1 ? 1.0 : base[i];
  for (int j = 0; j < k; j++) v += w[j] * U[(size_t)j * n + i];
  out[i] = v;
}

static int ofc_combine(ofcuda_step *s, const double *base, int tail_one, const double *U, int k, const double *w,
                       double *out)
{
  const int n = s->n;
  if (s->host) {
    for (int i = 0; i < n; i++) {
      double v = tail_one && i == n - 1 ? 1.0 : base[i];
      for (int j = 0; j < k; j++) v += w[j] * U[(size_t)j * n + i];
      out[i] = v;
    }
    return 0;
  }
  ofc_combine_dev_kernel<<<(n + 255) / 256, 256, 0, s->stream>>>(n, base, tail_one, U, k, w, out);
  return (int)cudaGetLastError();
}

static int ofc_sumsq(ofcuda_step *s, const double *V, int count, double *out)
{
  if (s->host) {
    for (int b = 0; b < count; b++) {
      double sum = 0;
      for (int i = 0; i < s->n; i++) sum += V[(size_t)b * s->n + i] * V[(size_t)b * s->n + i];
      out[b] = sum;
    }
    return 0;
  }
  ofc_sumsq_kernel<<<count, OFC_SUMSQ_THREADS, 0, s->stream>>>(s->n, V, out);
  return (int)cudaGetLastError();
}

/* the captured graphs, forgotten when what they hold changes (the velocity's parameters, the number of stages) */
static void ofc_graphs_clear(ofcuda_step *s)
{
  for (int k = 0; k <= OFC_STAGE_KMAX; k++)
    if (s->gexec[k]) cudaGraphExecDestroy(s->gexec[k]), s->gexec[k] = NULL;
}

extern "C" int ofcuda_step_set_velocity(ofcuda_step *s, ofcuda_ctx *vel, double a, double d, double B, double H,
                                        double mu0, int hydro, int (*grad)(void *, double, double[9]), void *gctx,
                                        int graph)
{
  if (vel && (s->host || !grad)) return OFC_STEP_ERR_ARG;
  if (vel != s->vel || a != s->va || d != s->vd || B != s->vB || H != s->vH || mu0 != s->vmu0 || hydro != s->vhydro)
    ofc_graphs_clear(s);
  s->vel      = vel;
  s->va       = a;
  s->vd       = d;
  s->vB       = B;
  s->vH       = H;
  s->vmu0     = mu0;
  s->vhydro   = hydro;
  s->grad     = grad;
  s->gctx     = gctx;
  s->graph_on = graph;
  return 0;
}

/* The step's sequence from the parameter block dpar on: stages, X1 into Y, the squared norms, and (device) the copies
   of X1, u_ns and the norms to the staging hst. Enqueued as it is, or captured once into a graph. */
static int ofc_stages_enqueue(ofcuda_step *s, int ns, int K, ofcuda_step_rhs rhs, void *ctx, const double *taus)
{
  const int     n = s->n, R1 = OFC_STAGE_KMAX + 1;
  const double *par = s->dpar;
  double       *dX0 = s->dpar, *dY = s->dst, *dU = dY + n, *dB = dU + (size_t)OFC_STAGES_MAX * n;
  double       *dR = dB + (size_t)OFC_STAGES_MAX * n, *dsq = s->dst + (size_t)OFC_STAGE_VECS * n;

  if (!s->host)
    OFC_STEP_TRY(cudaMemcpyAsync(s->dpar, s->hpar, sizeof(double) * OFC_PAR_SIZE(n), cudaMemcpyHostToDevice,
                                 s->stream));
  for (int i = 0; i < ns; i++) {
    double *ui = dU + (size_t)i * n, *bi = dB + (size_t)i * n;
    OFC_STEP_TRY(ofc_combine(s, dX0, 0, dU, i, par + OFC_PAR_A(n) + i * OFC_STAGES_MAX, dY));
    if (s->vel)
      OFC_STEP_TRY(ofcuda_velocity_device_gptr(s->vel, (void *)s->stream, 1, dY, par + OFC_PAR_G(n) + 9 * i, s->va,
                                               s->vd, s->vB, s->vH, s->vmu0, s->vhydro, bi));
    else
      OFC_STEP_TRY(rhs(ctx, i, taus[i], dY, bi));
    OFC_STEP_TRY(ofc_combine(s, bi, 1, dU, i, par + OFC_PAR_C(n) + i * OFC_STAGES_MAX, bi));
    OFC_STEP_TRY(ofc_gemv(s, 1, s->dX, bi, 0, ui));
    for (int k = 0; k <= K; k++) { /* r_k = b - P u after k corrections; the last one is the check */
      double *r = dR + ((size_t)i * R1 + k) * n;
      OFC_STEP_TRY(ofc_copy(s, r, bi, n));
      OFC_STEP_TRY(ofc_gemv(s, -1, s->dP, ui, 1, r));
      if (k < K) OFC_STEP_TRY(ofc_gemv(s, 1, s->dX, r, 1, ui));
    }
  }
  OFC_STEP_TRY(ofc_combine(s, dX0, 0, dU, ns, par + OFC_PAR_M(n), dY));
  OFC_STEP_TRY(ofc_sumsq(s, dU, OFC_STAGE_NORMS, dsq));
  if (!s->host) {
    OFC_STEP_TRY(cudaMemcpyAsync(s->hst, dY, sizeof(double) * n, cudaMemcpyDeviceToHost, s->stream));
    OFC_STEP_TRY(cudaMemcpyAsync(s->hst + n, dU + (size_t)(ns - 1) * n, sizeof(double) * n, cudaMemcpyDeviceToHost,
                                 s->stream));
    OFC_STEP_TRY(cudaMemcpyAsync(s->hst + 2 * n, dsq, sizeof(double) * OFC_STAGE_NORMS, cudaMemcpyDeviceToHost,
                                 s->stream));
  }
  return 0;
}

/* The graph of the sequence for ns stages and K planned corrections, captured on first use. The velocity kernel's
   split buffers are reserved by an uncaptured launch first (no allocation inside the capture). */
static int ofc_stages_graph(ofcuda_step *s, int ns, int K, cudaGraphExec_t *exec)
{
  cudaGraph_t g = NULL;
  int         err;

  if (s->gexec[K] && s->gns == ns) {
    *exec = s->gexec[K];
    return 0;
  }
  if (s->gns != ns) {
    ofc_graphs_clear(s);
    s->gns = ns;
  }
  OFC_STEP_TRY(cudaMemcpyAsync(s->dpar, s->hpar, sizeof(double) * OFC_PAR_SIZE(s->n), cudaMemcpyHostToDevice,
                               s->stream));
  OFC_STEP_TRY(ofcuda_velocity_device_gptr(s->vel, (void *)s->stream, 1, s->dpar, s->dpar + OFC_PAR_G(s->n), s->va,
                                           s->vd, s->vB, s->vH, s->vmu0, s->vhydro, s->dst));
  OFC_STEP_TRY(cudaStreamSynchronize(s->stream));
  OFC_STEP_TRY(cudaStreamBeginCapture(s->stream, cudaStreamCaptureModeRelaxed));
  err = ofc_stages_enqueue(s, ns, K, NULL, NULL, NULL);
  {
    const int end = (int)cudaStreamEndCapture(s->stream, &g);
    if (!err) err = end;
  }
  if (!err) err = (int)cudaGraphInstantiate(&s->gexec[K], g, 0);
  if (g) cudaGraphDestroy(g);
  if (err) {
    s->gexec[K] = NULL;
    return err;
  }
  s->st.graphs++;
  *exec = s->gexec[K];
  return 0;
}

extern "C" int ofcuda_step_stages(ofcuda_step *s, int ns, const double *a, const double *C, const double *m, double h,
                                  const double *X0, ofcuda_step_rhs rhs, void *ctx, double *X1, double *ulast, int *ok)
{
  const int     n = s->n, K = s->kplan, R1 = OFC_STAGE_KMAX + 1;
  double       *par = s->host ? s->dpar : s->hpar;
  const double *sq  = s->host ? s->dst + (size_t)OFC_STAGE_VECS * n : s->hst + 2 * n;
  const double *dY = s->dst, *dU = dY + n;
  double tu[OFC_STAGES_MAX]; /* the time's entry of each u_i: its row of P is shift e_n, so u_i's is b_i's / shift */
  double        taus[OFC_STAGES_MAX];
  int           pass = 1, plan = 0;

  *ok = 0;
  if (ns < 1 || ns > OFC_STAGES_MAX || !(h > 0) || (s->host ? !rhs : !s->vel)) return OFC_STEP_ERR_ARG;
  if (s->solver != OFCUDA_STEP_INVERSE || !s->factored || s->fsingular || s->use_lu || !s->have_inv) return 0;
  memset(par, 0, sizeof(double) * OFC_PAR_SIZE(n)); /* the last call's wait has emptied the staging */
  memcpy(par, X0, sizeof(double) * n);
  for (int i = 0; i < ns; i++) {
    double tau = X0[n - 1], t = 1;
    for (int j = 0; j < i; j++) {
      par[OFC_PAR_A(n) + i * OFC_STAGES_MAX + j] = a[i * ns + j];
      par[OFC_PAR_C(n) + i * OFC_STAGES_MAX + j] = C[i * ns + j] / h;
      tau += a[i * ns + j] * tu[j];
      t += C[i * ns + j] / h * tu[j];
    }
    par[OFC_PAR_M(n) + i] = m[i];
    tu[i]   = t / s->shift;
    taus[i] = tau;
    if (s->vel) OFC_STEP_TRY(s->grad(s->gctx, tau, &par[OFC_PAR_G(n) + 9 * i]));
  }
  if (s->vel && s->graph_on) {
    cudaGraphExec_t exec;
    const int       gerr = ofc_stages_graph(s, ns, K, &exec);
    if (gerr) { /* no graph here (a capture the runtime or cuBLAS refuses): the same sequence, launch by launch */
      (void)cudaGetLastError();
      s->graph_on       = 0;
      s->st.graph_error = gerr;
    } else
      OFC_STEP_TRY(cudaGraphLaunch(exec, s->stream));
  }
  if (!s->vel || !s->graph_on) OFC_STEP_TRY(ofc_stages_enqueue(s, ns, K, rhs, ctx, taus));
  OFC_STEP_TRY(ofc_wait(s));
  for (int i = 0; i < ns; i++) { /* the bound of ofcuda_step_solve_finish on every stage's final residual */
    const double scale = s->pnorm * sqrt(sq[i]) + sqrt(sq[OFC_STAGES_MAX + i]), bound = OFC_TOL * scale;
    const double res   = sqrt(sq[2 * OFC_STAGES_MAX + i * R1 + K]);
    int          first = K + 1;
    for (int k = K; k >= 0; k--)
      if (sqrt(sq[2 * OFC_STAGES_MAX + i * R1 + k]) <= bound) first = k;
    if (first > plan) plan = first;
    if (!(res <= bound)) pass = 0; /* NaN fails */
    else if (res / scale > s->st.bemax) s->st.bemax = res / scale;
  }
  s->st.steps++;
  s->st.solves += ns;
  s->st.corrections += (long)K * ns;
  /* a step handed back costs a transfer each way a stage: raise the plan at once, lower it only after
     OFC_STAGE_CALM steps in a row that needed less */
  if (plan >= K) {
    s->kplan = plan < OFC_STAGE_KMAX ? plan : OFC_STAGE_KMAX;
    s->calm  = 0;
  } else if (++s->calm >= OFC_STAGE_CALM) {
    s->kplan = K - 1;
    s->calm  = 0;
  }
  if (!pass) {
    s->st.redone++;
    return 0;
  }
  memcpy(X1, s->host ? dY : s->hst, sizeof(double) * n);
  memcpy(ulast, s->host ? dU + (size_t)(ns - 1) * n : s->hst + n, sizeof(double) * n);
  *ok = 1;
  return 0;
}

/* --- the block tangent of a Rosenbrock step (src/tangent.c, TangentStep; ofcuda.h): k directions and the stage
   tangents stay in the object's memory, every product with k columns is one GEMM (cuBLAS or BLAS) and every solve one
   getrs with k right-hand sides */

struct ofc_coef {
  double c[OFC_STAGES_MAX];
};

/* out = (base or 0) + sum_{j < nj} c_j U_j, U_j = U + j stride; count entries */
__global__ void ofc_block_combine_kernel(size_t count, const double *base, const double *U, size_t stride, int nj,
                                         ofc_coef c, double *out)
{
  const size_t i = (size_t)blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= count) return;
  double v = base ? base[i] : 0;
  for (int j = 0; j < nj; j++) v += c.c[j] * U[j * stride + i];
  out[i] = v;
}

static int ofc_block_combine(ofcuda_step *s, size_t count, const double *base, const double *U, size_t stride, int nj,
                             const ofc_coef &c, double *out)
{
  if (s->host) {
    for (size_t i = 0; i < count; i++) {
      double v = base ? base[i] : 0;
      for (int j = 0; j < nj; j++) v += c.c[j] * U[j * stride + i];
      out[i] = v;
    }
    return 0;
  }
  ofc_block_combine_kernel<<<(unsigned)((count + 255) / 256), 256, 0, s->stream>>>(count, base, U, stride, nj, c, out);
  return (int)cudaGetLastError();
}

/* D = alpha (K - P), n x n */
__global__ void ofc_block_diff_kernel(size_t count, double alpha, const double *P, double *K)
{
  const size_t i = (size_t)blockIdx.x * blockDim.x + threadIdx.x;
  if (i < count) K[i] = alpha * (K[i] - P[i]);
}

/* C (n x k) += alpha A (n x n) B (n x k) */
static int ofc_gemm_k(ofcuda_step *s, double alpha, const double *A, const double *B, int k, double *C)
{
  const double one = 1;
  if (s->host)
    dgemm_("N", "N", &s->n, &k, &s->n, &alpha, A, &s->n, B, &s->n, &one, C, &s->n);
  else
    OFC_BLAS_TRY(
        ofc_blas.gemm(s->blas, CUBLAS_OP_N, CUBLAS_OP_N, s->n, k, s->n, &alpha, A, s->n, B, s->n, &one, C, s->n));
  return 0;
}

/* B = W^{-1} B for nrhs columns, W = the block's factored step matrix */
static int ofc_block_getrs(ofcuda_step *s, int nrhs, double *B)
{
  int info;
  if (s->host)
    dgetrs_("N", &s->n, &nrhs, s->dBW, &s->n, s->dBpiv, B, &s->n, &info);
  else
    OFC_SOLVER_TRY(ofc_solver.getrs(s->cus, CUBLAS_OP_N, s->n, nrhs, s->dBW, s->n, s->dBpiv, B, s->n, s->dinfo));
  return 0;
}

extern "C" int ofcuda_step_block_set(ofcuda_step *s, int k, int stages, const double *T)
{
  const size_t nk = (size_t)s->n * k, nn = (size_t)s->n * s->n;

  if (k < 1 || stages < 1 || stages > OFC_STAGES_MAX) return OFC_STEP_ERR_ARG;
  if (k > s->bk || stages > s->bstages) {
    const int kk = k > s->bk ? k : s->bk, ss = stages > s->bstages ? stages : s->bstages;
    ofc_free(s, s->dBT);
    ofc_free(s, s->dBY);
    ofc_free(s, s->dBU);
    s->dBT = s->dBY = s->dBU = NULL;
    s->bk = s->bstages = 0;
    OFC_STEP_TRY(ofc_alloc(s, &s->dBT, (size_t)s->n * kk));
    OFC_STEP_TRY(ofc_alloc(s, &s->dBY, (size_t)s->n * kk));
    OFC_STEP_TRY(ofc_alloc(s, &s->dBU, (size_t)ss * s->n * kk));
    if (!s->dBW) {
      OFC_STEP_TRY(ofc_alloc(s, &s->dBW, nn));
      OFC_STEP_TRY(ofc_alloc(s, &s->dBK, nn));
      if (s->host) {
        if (!(s->dBpiv = (int *)calloc(s->n, sizeof(int)))) return OFC_STEP_ERR_MEM;
      } else
        OFC_STEP_TRY(cudaMalloc(&s->dBpiv, sizeof(int) * s->n));
    }
    if (!s->host) {
      cudaFreeHost(s->hB);
      s->hB = NULL;
      OFC_STEP_TRY(cudaMallocHost(&s->hB, sizeof(double) * (size_t)s->n * kk));
    }
    s->bk = kk, s->bstages = ss;
  }
  if (s->host) {
    memcpy(s->dBT, T, sizeof(double) * nk);
    return 0;
  }
  OFC_STEP_TRY(cudaStreamSynchronize(s->stream));
  memcpy(s->hB, T, sizeof(double) * nk);
  OFC_STEP_TRY(cudaMemcpyAsync(s->dBT, s->hB, sizeof(double) * nk, cudaMemcpyHostToDevice, s->stream));
  return 0;
}

extern "C" int ofcuda_step_block_get(ofcuda_step *s, int k, double *T)
{
  const size_t nk = (size_t)s->n * k;

  if (k < 1 || k > s->bk) return OFC_STEP_ERR_ARG;
  if (s->host) {
    memcpy(T, s->dBT, sizeof(double) * nk);
    return 0;
  }
  OFC_STEP_TRY(cudaMemcpyAsync(s->hB, s->dBT, sizeof(double) * nk, cudaMemcpyDeviceToHost, s->stream));
  OFC_STEP_TRY(cudaStreamSynchronize(s->stream));
  memcpy(T, s->hB, sizeof(double) * nk);
  return 0;
}

extern "C" int ofcuda_step_block_factor(ofcuda_step *s, int *singular)
{
  if (!s->dBW) return OFC_STEP_ERR_ARG;
  OFC_STEP_TRY(ofc_copy(s, s->dBW, s->dP, (size_t)s->n * s->n));
  if (s->host)
    dgetrf_(&s->n, &s->n, s->dBW, &s->n, s->dBpiv, s->hinfo);
  else {
    OFC_SOLVER_TRY(ofc_solver.getrf(s->cus, s->n, s->n, s->dBW, s->n, s->dwork, s->dBpiv, s->dinfo));
    OFC_STEP_TRY(cudaMemcpyAsync(s->hinfo, s->dinfo, sizeof(int), cudaMemcpyDeviceToHost, s->stream));
    OFC_STEP_TRY(cudaStreamSynchronize(s->stream));
  }
  if (*s->hinfo < 0) return OFC_STEP_ERR_CUSOLVER;
  *singular = *s->hinfo > 0;
  return 0;
}

extern "C" int ofcuda_step_block_solve1(ofcuda_step *s, const double *b, double *x)
{
  if (!s->dBW) return OFC_STEP_ERR_ARG;
  if (s->host) {
    memcpy(x, b, sizeof(double) * s->n);
    return ofc_block_getrs(s, 1, x);
  }
  memcpy(s->hx, b, sizeof(double) * s->n);
  OFC_STEP_TRY(cudaMemcpyAsync(s->dx, s->hx, sizeof(double) * s->n, cudaMemcpyHostToDevice, s->stream));
  OFC_STEP_TRY(ofc_block_getrs(s, 1, s->dx));
  OFC_STEP_TRY(cudaMemcpyAsync(s->hx, s->dx, sizeof(double) * s->n, cudaMemcpyDeviceToHost, s->stream));
  OFC_STEP_TRY(cudaStreamSynchronize(s->stream));
  memcpy(x, s->hx, sizeof(double) * s->n);
  return 0;
}

extern "C" int ofcuda_step_block_stage(ofcuda_step *s, int i, int k, const double *a, const double *c, double alpha)
{
  const size_t nk = (size_t)s->n * k, stride = (size_t)s->n * s->bk;
  ofc_coef     ca, cc;

  if (i < 0 || i >= s->bstages || k < 1 || k > s->bk) return OFC_STEP_ERR_ARG;
  for (int j = 0; j < i; j++) ca.c[j] = a[j], cc.c[j] = c[j];
  OFC_STEP_TRY(ofc_block_combine(s, nk, s->dBT, s->dBU, stride, i, ca, s->dBY));
  OFC_STEP_TRY(ofc_block_combine(s, nk, NULL, s->dBU, stride, i, cc, s->dBU + i * stride));
  return ofc_gemm_k(s, alpha, s->dP, s->dBY, k, s->dBU + i * stride);
}

extern "C" int ofcuda_step_block_keep(ofcuda_step *s)
{
  if (!s->dBK) return OFC_STEP_ERR_ARG;
  return ofc_copy(s, s->dBK, s->dP, (size_t)s->n * s->n);
}

extern "C" int ofcuda_step_block_diff(ofcuda_step *s, int i, int k, double alpha)
{
  const size_t nn = (size_t)s->n * s->n, stride = (size_t)s->n * s->bk;

  if (i < 0 || i >= s->bstages || k < 1 || k > s->bk) return OFC_STEP_ERR_ARG;
  if (s->host)
    for (size_t e = 0; e < nn; e++) s->dBK[e] = alpha * (s->dBK[e] - s->dP[e]);
  else {
    ofc_block_diff_kernel<<<(unsigned)((nn + 255) / 256), 256, 0, s->stream>>>(nn, alpha, s->dP, s->dBK);
    OFC_STEP_TRY(cudaGetLastError());
  }
  return ofc_gemm_k(s, 1, s->dBK, s->dBT, k, s->dBU + i * stride);
}

extern "C" int ofcuda_step_block_stage_solve(ofcuda_step *s, int i, int k)
{
  if (i < 0 || i >= s->bstages || k < 1 || k > s->bk) return OFC_STEP_ERR_ARG;
  return ofc_block_getrs(s, k, s->dBU + (size_t)i * s->n * s->bk);
}

extern "C" int ofcuda_step_block_advance(ofcuda_step *s, int stages, int k, const double *m)
{
  const size_t nk = (size_t)s->n * k, stride = (size_t)s->n * s->bk;
  ofc_coef     cm;

  if (stages < 1 || stages > s->bstages || k < 1 || k > s->bk) return OFC_STEP_ERR_ARG;
  for (int j = 0; j < stages; j++) cm.c[j] = m[j];
  /* T += sum m_j U_j, in place: each entry reads only itself and the U_j */
  return ofc_block_combine(s, nk, s->dBT, s->dBU, stride, stages, cm, s->dBT);
}

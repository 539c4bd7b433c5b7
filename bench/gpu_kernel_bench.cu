/* gpu_kernel_bench: standalone check and timing of the ofcuda right-hand side, no PETSc needed.
   Compares every launch shape against a double-precision CPU model of the same formulas written here
   (1e-12 relative), then times one-filament latency (cudaEvent, median of 200) and batched
   throughput, next to a naive thread-per-bead kernel on the same card. Build (see bench/gpu.sh):
     nvcc -O3 -arch=sm_90 -Icuda bench/gpu_kernel_bench.cu cuda/ofcuda.cu -o .gpubin/gpu_kernel_bench */
#include "ofcuda.h"

#include <cuda_runtime.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#define CHECK_CUDA(call) \
  do { \
    cudaError_t e_ = (call); \
    if (e_ != cudaSuccess) { \
      fprintf(stderr, "%s:%d: CUDA error %d: %s\n", __FILE__, __LINE__, (int)e_, cudaGetErrorString(e_)); \
      exit(2); \
    } \
  } while (0)
#define CHECK_OFC(call) \
  do { \
    int e_ = (call); \
    if (e_) { \
      fprintf(stderr, "%s:%d: ofcuda error %d: %s\n", __FILE__, __LINE__, e_, ofcuda_error_string(e_)); \
      exit(2); \
    } \
  } while (0)

static char gpu_name[256];

struct Model {
  int    N, dim;
  double a, d, B, H, mu0, G[9];
};

static double urand(uint64_t *s) /* splitmix64 */
{
  uint64_t z = (*s += 0x9e3779b97f4a7c15ull);
  z          = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z          = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return (double)((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
}

/* Paper-like parameters in units L = 1, S = 1, 8 pi eta = 1: mu = 1e6, K = 16, d/a = 0.9961. */
static Model model_make(int N, int dim, uint64_t *rng)
{
  Model m;
  m.N   = N;
  m.dim = dim;
  m.a   = 1.0 / (N - 1);
  m.d   = 0.9961 * m.a;
  m.B   = 1.0 / 1e6;
  m.H   = 16.0 * m.B / (m.d * m.d);
  m.mu0 = 8.0 / (3.0 * m.d);
  for (int k = 0; k < 9; k++) m.G[k] = 2.0 * urand(rng) - 1.0; /* full matrix: catches index slips */
  return m;
}

/* Chains of several kinds: 0 random walk (bonds 0.7..1.3 a), 1 compressed (spacing 0.3..0.9 d, so
   neighbours and next neighbours overlap), 2 coil (random directions, non-neighbour overlaps),
   3 nearly straight and far from the origin, 4 closed square whose last bead sits exactly on the first
   (a coincident non-neighbour pair, R = 0). */
static void make_chain(const Model &m, int kind, uint64_t *rng, double *R)
{
  const int N = m.N, dim = m.dim;
  double    x[3] = {urand(rng), urand(rng), dim == 3 ? urand(rng) : 0.0}, t[3] = {0.0, 1.0, 0.0};
  if (kind == 3) x[0] += 10.0;
  for (int i = 0; i < N; i++) {
    if (kind == 4 && N >= 5 && i < 5) {
      const double sq[5][2] = {
        {0, 0},
        {1, 0},
        {1, 1},
        {0, 1},
        {0, 0}
      };
      for (int c = 0; c < dim; c++) R[i * dim + c] = c < 2 ? m.a * sq[i][c] : 0.0;
      if (i == 4) { /* carry on downwards from the corner */
        for (int c = 0; c < 3; c++) x[c] = c < dim ? R[i * dim + c] : 0.0;
        t[0] = 0.0;
        t[1] = -1.0;
        x[1] -= m.a;
      }
      continue;
    }
    for (int c = 0; c < dim; c++) R[i * dim + c] = x[c];
    double turn = kind == 0 ? 0.5 : kind == 1 ? 0.3 : kind == 2 ? 3.0 : 1e-3, len;
    switch (kind) {
    case 1:
      len = m.d * (0.3 + 0.6 * urand(rng));
      break;
    case 2:
      len = m.a * (0.5 + 0.5 * urand(rng));
      break;
    case 3:
      len = m.a * (1.0 + 1e-3 * (urand(rng) - 0.5));
      break;
    default:
      len = m.a * (0.7 + 0.6 * urand(rng));
    }
    double nrm = 0.0;
    for (int c = 0; c < dim; c++) {
      t[c] += turn * (2.0 * urand(rng) - 1.0);
      nrm += t[c] * t[c];
    }
    nrm = sqrt(nrm);
    for (int c = 0; c < dim; c++) {
      t[c] /= nrm;
      x[c] += len * t[c];
    }
  }
}

/* CPU model written from the formulas, independent of the kernel's arrangement. F has N*3 entries. */
static void ref_forces(const Model &m, const double *R, double *F)
{
  const int           N = m.N, dim = m.dim;
  std::vector<double> u((N - 1) * 3, 0.0), l(N - 1), g((N - 1) * 3, 0.0);
  for (int k = 0; k < N - 1; k++) {
    double b[3] = {0, 0, 0};
    for (int c = 0; c < dim; c++) b[c] = R[(k + 1) * dim + c] - R[k * dim + c];
    l[k] = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    for (int c = 0; c < 3; c++) u[k * 3 + c] = b[c] / l[k];
  }
  for (int k = 0; k < N - 1; k++) {
    for (int c = 0; c < 3; c++) g[k * 3 + c] = (m.H / m.a) * (l[k] - m.a) * u[k * 3 + c];
    for (int o = k - 1; o <= k + 1; o += 2) { /* bending pairs (k-1, k) and (k, k+1) */
      if (o < 0 || o > N - 2) continue;
      double cs = 0.0;
      for (int c = 0; c < 3; c++) cs += u[o * 3 + c] * u[k * 3 + c];
      for (int c = 0; c < 3; c++) g[k * 3 + c] -= (m.B / m.a) * (u[o * 3 + c] - cs * u[k * 3 + c]) / l[k];
    }
  }
  for (int i = 0; i < N; i++)
    for (int c = 0; c < 3; c++) F[i * 3 + c] = (i <= N - 2 ? g[i * 3 + c] : 0.0) - (i >= 1 ? g[(i - 1) * 3 + c] : 0.0);
}

static double ref_energy(const Model &m, const double *R)
{
  const int N = m.N, dim = m.dim;
  double    E = 0.0, u[2][3] = {{0}};
  for (int k = 0; k < N - 1; k++) {
    double b[3] = {0, 0, 0};
    for (int c = 0; c < dim; c++) b[c] = R[(k + 1) * dim + c] - R[k * dim + c];
    const double l = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    for (int c = 0; c < 3; c++) u[k % 2][c] = b[c] / l;
    E += m.H / (2.0 * m.a) * (l - m.a) * (l - m.a);
    if (k >= 1) E += m.B / m.a * (1.0 - (u[0][0] * u[1][0] + u[0][1] * u[1][1] + u[0][2] * u[1][2]));
  }
  return E;
}

/* The oracle itself: its forces must be -grad E (central differences). */
static int check_oracle(void)
{
  uint64_t rng   = 99;
  int      nfail = 0;
  for (int N : {3, 7, 40})
    for (int dim = 2; dim <= 3; dim++) {
      const Model         m = model_make(N, dim, &rng);
      std::vector<double> R(N * dim), F(N * 3);
      make_chain(m, 0, &rng, R.data());
      ref_forces(m, R.data(), F.data());
      double err = 0.0, fmax = 0.0;
      for (int i = 0; i < N; i++)
        for (int c = 0; c < dim; c++) {
          const double h = 1e-6 * m.a, x = R[i * dim + c];
          R[i * dim + c]  = x + h;
          const double Ep = ref_energy(m, R.data());
          R[i * dim + c]  = x - h;
          const double Em = ref_energy(m, R.data());
          R[i * dim + c]  = x;
          err             = std::max(err, fabs(-(Ep - Em) / (2 * h) - F[i * 3 + c]));
          fmax            = std::max(fmax, fabs(F[i * 3 + c]));
        }
      const bool ok = err <= 1e-6 * fmax;
      nfail += !ok;
      if (!ok) printf("  oracle forces differ from -grad E: N %d dim %d rel err %.2e FAIL\n", N, dim, err / fmax);
    }
  printf("== oracle forces vs finite differences of the energy: %s\n", nfail ? "FAIL" : "ok");
  return nfail;
}

static void ref_velocity(const Model &m, int hydro, const double *R, double *V)
{
  const int           N = m.N, dim = m.dim;
  std::vector<double> F(N * 3);
  ref_forces(m, R, F.data());
  for (int i = 0; i < N; i++) {
    double v[3];
    for (int c = 0; c < 3; c++) v[c] = m.mu0 * F[i * 3 + c];
    for (int j = 0; hydro == 0 && j < N; j++) {
      if (j == i) continue;
      double r[3] = {0, 0, 0};
      for (int c = 0; c < dim; c++) r[c] = R[i * dim + c] - R[j * dim + c];
      const double Rr = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
      double       A, C;
      if (Rr == 0.0) {
        A = m.mu0;
        C = 0.0;
      } else if (Rr >= m.d) {
        A = 1.0 / Rr + m.d * m.d / (6.0 * Rr * Rr * Rr);
        C = 1.0 / (Rr * Rr * Rr) - m.d * m.d / (2.0 * pow(Rr, 5));
      } else {
        A = m.mu0 * (1.0 - 9.0 * Rr / (16.0 * m.d));
        C = m.mu0 * 3.0 / (16.0 * m.d * Rr);
      }
      const double rf = r[0] * F[j * 3] + r[1] * F[j * 3 + 1] + r[2] * F[j * 3 + 2];
      for (int c = 0; c < 3; c++) v[c] += A * F[j * 3 + c] + C * rf * r[c];
    }
    for (int c = 0; c < dim; c++) {
      double u0 = 0.0;
      for (int e = 0; e < dim; e++) u0 += m.G[c * 3 + e] * R[i * dim + e];
      V[i * dim + c] = v[c] + u0;
    }
  }
}

/* max|V - Vref| / max|Vref| per filament, worst over the batch; NaN (an unwritten output) fails. */
static double batch_error(int nb, int n, const double *V, const double *Vref)
{
  double worst = 0.0;
  for (int b = 0; b < nb; b++) {
    double e = 0.0, s = 0.0;
    for (int k = 0; k < n; k++) {
      const double dv = fabs(V[b * n + k] - Vref[b * n + k]);
      if (!(dv <= e)) e = dv; /* NaN propagates */
      s = std::max(s, fabs(Vref[b * n + k]));
    }
    const double rel = e / s;
    if (!(rel <= worst)) worst = rel;
  }
  return worst;
}

__global__ void rsqrt_probe(int n, const double *x, double *y)
{
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n) y[i] = rsqrt(x[i]);
}

/* The pair kernel trusts the device's double rsqrt: report its error against 1 / sqrt on the host. */
static void check_rsqrt(void)
{
  const int           n   = 1 << 20;
  uint64_t            rng = 5;
  std::vector<double> x(n), y(n);
  for (int i = 0; i < n; i++) x[i] = pow(10.0, 16.0 * urand(&rng) - 10.0);
  double *dx, *dy;
  CHECK_CUDA(cudaMalloc(&dx, sizeof(double) * n));
  CHECK_CUDA(cudaMalloc(&dy, sizeof(double) * n));
  CHECK_CUDA(cudaMemcpy(dx, x.data(), sizeof(double) * n, cudaMemcpyHostToDevice));
  rsqrt_probe<<<(n + 255) / 256, 256>>>(n, dx, dy);
  CHECK_CUDA(cudaGetLastError());
  CHECK_CUDA(cudaMemcpy(y.data(), dy, sizeof(double) * n, cudaMemcpyDeviceToHost));
  double e = 0.0;
  for (int i = 0; i < n; i++) e = std::max(e, fabs(y[i] * sqrt(x[i]) - 1.0));
  printf("== device rsqrt(double): max relative error %.2e over 2^20 arguments in [1e-10, 1e6]\n", e);
  CHECK_CUDA(cudaFree(dx));
  CHECK_CUDA(cudaFree(dy));
}

static int run_checks(void)
{
  check_rsqrt();
  const int    Ns[]  = {3, 5, 7, 64, 256, 1000, 4096};
  const double tol   = 1e-12;
  uint64_t     rng   = 12345;
  int          nfail = 0;
  printf("== correctness on %s: GPU vs CPU model, max-norm relative error, tolerance %.0e\n", gpu_name, tol);
  for (int N : Ns)
    for (int dim = 2; dim <= 3; dim++)
      for (int hydro = 0; hydro <= 1; hydro++) {
        const Model         m  = model_make(N, dim, &rng);
        const int           nb = 6, n = N * dim;
        const int           kinds[nb] = {N == 5 ? 4 : 0, 1, 2, 3, 0, 1};
        std::vector<double> R(nb * n), Vref(nb * n), V(nb * n);
        for (int b = 0; b < nb; b++) {
          make_chain(m, kinds[b], &rng, &R[b * n]);
          ref_velocity(m, hydro, &R[b * n], &Vref[b * n]);
        }
        ofcuda_ctx *ctx;
        CHECK_OFC(ofcuda_create(N, dim, 1, &ctx)); /* capacity 1: the batch calls below must grow it */
        double *dR, *dV;
        CHECK_CUDA(cudaMalloc(&dR, sizeof(double) * nb * n));
        CHECK_CUDA(cudaMalloc(&dV, sizeof(double) * nb * n));
        CHECK_CUDA(cudaMemcpy(dR, R.data(), sizeof(double) * nb * n, cudaMemcpyHostToDevice));
        /* launch shapes (targets per thread, nsplit); 0 = automatic, 100000 is clamped to N */
        const int tpts[] = {0, 1, 2, 1, 2, 1, 2}, nsplits[] = {0, 1, 1, 3, 2, 64, 100000};
        double    worst = 0.0;
        for (int k = 0; k < 7; k++) {
          CHECK_OFC(ofcuda_set_tuning(ctx, tpts[k], nsplits[k]));
          CHECK_CUDA(cudaMemset(dV, 0xff, sizeof(double) * nb * n)); /* NaN poison */
          CHECK_OFC(ofcuda_velocity_device(ctx, nb, dR, m.G, m.a, m.d, m.B, m.H, m.mu0, hydro, dV));
          CHECK_OFC(ofcuda_synchronize(ctx));
          CHECK_CUDA(cudaMemcpy(V.data(), dV, sizeof(double) * nb * n, cudaMemcpyDeviceToHost));
          worst = std::max(worst, batch_error(nb, n, V.data(), Vref.data()));
          if (!(worst <= tol)) break;
        }
        CHECK_OFC(ofcuda_set_tuning(ctx, 0, 0));
        /* host interface, staged copies and mapped host memory, one filament at a time (automatic
           split) and the whole batch; consecutive calls differ, so a missed store shows up */
        for (long mapped : {0L, 1L << 30}) {
          CHECK_OFC(ofcuda_set_mapped_max(ctx, mapped));
          for (int b = 0; b < nb && worst <= tol; b++) {
            std::fill(V.begin(), V.begin() + n, NAN);
            CHECK_OFC(ofcuda_velocity(ctx, 1, &R[b * n], m.G, m.a, m.d, m.B, m.H, m.mu0, hydro, V.data()));
            worst = std::max(worst, batch_error(1, n, V.data(), &Vref[b * n]));
          }
          std::fill(V.begin(), V.end(), NAN);
          CHECK_OFC(ofcuda_velocity(ctx, nb, R.data(), m.G, m.a, m.d, m.B, m.H, m.mu0, hydro, V.data()));
          if (worst <= tol) worst = std::max(worst, batch_error(nb, n, V.data(), Vref.data()));
        }
        const bool ok = worst <= tol;
        nfail += !ok;
        printf("  N %5d dim %d %-5s  max rel err %.2e  %s\n", N, dim, hydro ? "local" : "rpy", worst,
               ok ? "ok" : "FAIL");
        CHECK_CUDA(cudaFree(dR));
        CHECK_CUDA(cudaFree(dV));
        CHECK_OFC(ofcuda_destroy(ctx));
      }

  /* more filaments than one grid dimension holds (65535): the launcher must split the batch */
  for (int hydro = 0; hydro <= 1; hydro++)
    for (int nsplit = 0; nsplit <= 2; nsplit += 2) {
      const Model         m  = model_make(3, 3, &rng);
      const int           nb = 70001, n = 9;
      std::vector<double> R(nb * n), Vref(nb * n), V(nb * n, NAN);
      for (int b = 0; b < nb; b++) {
        make_chain(m, b % 4, &rng, &R[b * n]);
        ref_velocity(m, hydro, &R[b * n], &Vref[b * n]);
      }
      ofcuda_ctx *ctx;
      CHECK_OFC(ofcuda_create(3, 3, 16, &ctx));
      CHECK_OFC(ofcuda_set_tuning(ctx, 0, nsplit));
      CHECK_OFC(ofcuda_velocity(ctx, nb, R.data(), m.G, m.a, m.d, m.B, m.H, m.mu0, hydro, V.data()));
      const double e  = batch_error(nb, n, V.data(), Vref.data());
      const bool   ok = e <= tol;
      nfail += !ok;
      printf("  N     3 dim 3 %-5s  nb %d nsplit %d  max rel err %.2e  %s\n", hydro ? "local" : "rpy", nb, nsplit, e,
             ok ? "ok" : "FAIL");
      CHECK_OFC(ofcuda_destroy(ctx));
    }

  /* argument errors come back as codes, not crashes */
  {
    ofcuda_ctx *ctx = NULL;
    const bool  ok  = ofcuda_create(2, 3, 1, &ctx) != 0 && ofcuda_create(8, 4, 1, &ctx) != 0;
    nfail += !ok;
    printf("  invalid arguments rejected: %s\n", ok ? "ok" : "FAIL");
  }
  printf("== correctness: %d failure(s)\n", nfail);
  return nfail;
}

/* Baseline on the same card: forces in one launch, then one thread per target bead over all sources
   in global memory (the design brief's "naive" kernel). */
template <int DIM>
__global__ void naive_forces(Model m, const double *R, double *F)
{
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= m.N) return;
  auto g = [&](int k, double *gk) {
    for (int c = 0; c < DIM; c++) gk[c] = 0.0;
    if (k < 0 || k > m.N - 2) return;
    double u[3][DIM], l[3];
    for (int o = -1; o <= 1; o++) {
      const int q = k + o;
      if (q < 0 || q > m.N - 2) continue;
      double s = 0.0;
      for (int c = 0; c < DIM; c++)
        s += (R[(q + 1) * DIM + c] - R[q * DIM + c]) * (R[(q + 1) * DIM + c] - R[q * DIM + c]);
      l[o + 1] = sqrt(s);
      for (int c = 0; c < DIM; c++) u[o + 1][c] = (R[(q + 1) * DIM + c] - R[q * DIM + c]) / l[o + 1];
    }
    for (int c = 0; c < DIM; c++) gk[c] = m.H / m.a * (l[1] - m.a) * u[1][c];
    for (int o = 0; o <= 2; o += 2) {
      const int q = k + o - 1;
      if (q < 0 || q > m.N - 2) continue;
      double cs = 0.0;
      for (int c = 0; c < DIM; c++) cs += u[o][c] * u[1][c];
      for (int c = 0; c < DIM; c++) gk[c] -= m.B / m.a * (u[o][c] - cs * u[1][c]) / l[1];
    }
  };
  double g1[DIM], g0[DIM];
  g(i, g1);
  g(i - 1, g0);
  for (int c = 0; c < DIM; c++) F[i * DIM + c] = g1[c] - g0[c];
}

template <int DIM>
__global__ void naive_rpy(Model m, const double *R, const double *F, double *V)
{
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= m.N) return;
  double v[DIM];
  for (int c = 0; c < DIM; c++) v[c] = m.mu0 * F[i * DIM + c];
  for (int j = 0; j < m.N; j++) {
    if (j == i) continue;
    double r[DIM], r2 = 0.0, rf = 0.0;
    for (int c = 0; c < DIM; c++) {
      r[c] = R[i * DIM + c] - R[j * DIM + c];
      r2 += r[c] * r[c];
      rf += r[c] * F[j * DIM + c];
    }
    const double Rr = sqrt(r2);
    double       A, C;
    if (Rr >= m.d) {
      A = 1.0 / Rr + m.d * m.d / (6.0 * Rr * r2);
      C = 1.0 / (Rr * r2) - m.d * m.d / (2.0 * Rr * r2 * r2);
    } else {
      A = m.mu0 * (1.0 - 9.0 * Rr / (16.0 * m.d));
      C = Rr > 0.0 ? m.mu0 * 3.0 / (16.0 * m.d * Rr) : 0.0;
    }
    for (int c = 0; c < DIM; c++) v[c] += A * F[j * DIM + c] + C * rf * r[c];
  }
  for (int c = 0; c < DIM; c++) {
    double u0 = 0.0;
    for (int e = 0; e < DIM; e++) u0 += m.G[c * 3 + e] * R[i * DIM + e];
    V[i * DIM + c] = v[c] + u0;
  }
}

static double median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

/* Median kernel time of reps launches, each between its own pair of events (launch gaps excluded). */
template <typename Launch>
static double event_median_us(cudaStream_t s, int reps, Launch launch)
{
  cudaEvent_t e0, e1;
  CHECK_CUDA(cudaEventCreate(&e0));
  CHECK_CUDA(cudaEventCreate(&e1));
  for (int k = 0; k < 20; k++) launch();
  std::vector<double> t(reps);
  for (int k = 0; k < reps; k++) {
    float ms;
    CHECK_CUDA(cudaEventRecord(e0, s));
    launch();
    CHECK_CUDA(cudaEventRecord(e1, s));
    CHECK_CUDA(cudaEventSynchronize(e1));
    CHECK_CUDA(cudaEventElapsedTime(&ms, e0, e1));
    t[k] = 1e3 * ms;
  }
  CHECK_CUDA(cudaEventDestroy(e0));
  CHECK_CUDA(cudaEventDestroy(e1));
  return median(t);
}

static void run_latency(void)
{
  uint64_t rng = 777;
  printf("== one-filament latency on %s (median of 200; kernel = cudaEvent around the launch on device\n"
         "   arrays; host = wall clock of ofcuda_velocity, host arrays in and out, through staged copies\n"
         "   or mapped host memory; naive = thread-per-bead forces + RPY, two launches, cudaEvent)\n",
         gpu_name);
  printf("  %-5s %-3s %-10s %10s %12s %12s %10s\n", "N", "dim", "shape", "kernel_us", "host_copy_us", "host_map_us",
         "naive_us");
  for (int N : {64, 256, 1024})
    for (int dim = 2; dim <= 3; dim++) {
      const Model         m = model_make(N, dim, &rng);
      const int           n = N * dim;
      std::vector<double> R(n), V(n);
      make_chain(m, 0, &rng, R.data());
      ofcuda_ctx *ctx;
      CHECK_OFC(ofcuda_create(N, dim, 1, &ctx));
      cudaStream_t s = (cudaStream_t)ofcuda_stream(ctx);
      double      *dR, *dV, *dF;
      CHECK_CUDA(cudaMalloc(&dR, sizeof(double) * n));
      CHECK_CUDA(cudaMalloc(&dV, sizeof(double) * n));
      CHECK_CUDA(cudaMalloc(&dF, sizeof(double) * n));
      CHECK_CUDA(cudaMemcpy(dR, R.data(), sizeof(double) * n, cudaMemcpyHostToDevice));
      const double tnaive = event_median_us(s, 200, [&]() {
        if (dim == 2) {
          naive_forces<2><<<(N + 127) / 128, 128, 0, s>>>(m, dR, dF);
          naive_rpy<2><<<(N + 127) / 128, 128, 0, s>>>(m, dR, dF, dV);
        } else {
          naive_forces<3><<<(N + 127) / 128, 128, 0, s>>>(m, dR, dF);
          naive_rpy<3><<<(N + 127) / 128, 128, 0, s>>>(m, dR, dF, dV);
        }
        CHECK_CUDA(cudaGetLastError());
      });
      for (int nsplit : {0, 1, 2, 4, 8, 16}) {
        if (nsplit > N / 32) continue;
        CHECK_OFC(ofcuda_set_tuning(ctx, nsplit ? 1 : 0, nsplit));
        const double tk = event_median_us(
            s, 200, [&]() { CHECK_OFC(ofcuda_velocity_device(ctx, 1, dR, m.G, m.a, m.d, m.B, m.H, m.mu0, 0, dV)); });
        double       th[2];
        for (int mode = 0; mode < 2; mode++) { /* 0: staged copies, 1: mapped host memory */
          std::vector<double> tw(200);
          CHECK_OFC(ofcuda_set_mapped_max(ctx, mode ? 1L << 30 : 0));
          for (int k = 0; k < 220; k++) {
            auto t0 = std::chrono::steady_clock::now();
            CHECK_OFC(ofcuda_velocity(ctx, 1, R.data(), m.G, m.a, m.d, m.B, m.H, m.mu0, 0, V.data()));
            auto t1 = std::chrono::steady_clock::now();
            if (k >= 20) tw[k - 20] = std::chrono::duration<double, std::micro>(t1 - t0).count();
          }
          th[mode] = median(tw);
        }
        CHECK_OFC(ofcuda_set_mapped_max(ctx, -1));
        char shape[32];
        snprintf(shape, sizeof(shape), nsplit ? "split %d" : "auto", nsplit);
        printf("  %-5d %-3d %-10s %10.2f %12.2f %12.2f %10.2f\n", N, dim, shape, tk, th[0], th[1], tnaive);
      }
      CHECK_CUDA(cudaFree(dR));
      CHECK_CUDA(cudaFree(dV));
      CHECK_CUDA(cudaFree(dF));
      CHECK_OFC(ofcuda_destroy(ctx));
    }
}

static void run_throughput(void)
{
  uint64_t rng = 4242;
  printf("== batched throughput on %s (events around repeated launches; pairs = nb N^2)\n", gpu_name);
  printf("  %-5s %-3s %-6s %-6s %12s %12s %12s\n", "N", "dim", "nb", "tpt", "launch_us", "us/filament", "pairs/s");
  for (int N : {256, 1024})
    for (int dim = 2; dim <= 3; dim++) {
      const Model         m = model_make(N, dim, &rng);
      const int           n = N * dim, nbmax = N <= 256 ? 8192 : 2048;
      std::vector<double> R((size_t)nbmax * n);
      for (int b = 0; b < nbmax; b++) make_chain(m, b % 4, &rng, &R[(size_t)b * n]);
      ofcuda_ctx *ctx;
      CHECK_OFC(ofcuda_create(N, dim, nbmax, &ctx));
      cudaStream_t s = (cudaStream_t)ofcuda_stream(ctx);
      double      *dR, *dV;
      CHECK_CUDA(cudaMalloc(&dR, sizeof(double) * nbmax * n));
      CHECK_CUDA(cudaMalloc(&dV, sizeof(double) * nbmax * n));
      CHECK_CUDA(cudaMemcpy(dR, R.data(), sizeof(double) * nbmax * n, cudaMemcpyHostToDevice));
      cudaEvent_t e0, e1;
      CHECK_CUDA(cudaEventCreate(&e0));
      CHECK_CUDA(cudaEventCreate(&e1));
      for (int nb = 1; nb <= nbmax; nb *= 2)
        for (int tpt : {0, 1, 2}) {
          if (tpt && nb < nbmax) continue; /* fixed shapes only at the largest batch */
          CHECK_OFC(ofcuda_set_tuning(ctx, tpt, 0));
          auto launch = [&]() {
            CHECK_OFC(ofcuda_velocity_device(ctx, nb, dR, m.G, m.a, m.d, m.B, m.H, m.mu0, 0, dV));
          };
          for (int k = 0; k < 3; k++) launch();
          float ms;
          CHECK_CUDA(cudaEventRecord(e0, s));
          launch();
          CHECK_CUDA(cudaEventRecord(e1, s));
          CHECK_CUDA(cudaEventSynchronize(e1));
          CHECK_CUDA(cudaEventElapsedTime(&ms, e0, e1));
          const int reps = std::max(5, std::min(500, (int)(50.0 / std::max(ms, 1e-3f))));
          CHECK_CUDA(cudaEventRecord(e0, s));
          for (int k = 0; k < reps; k++) launch();
          CHECK_CUDA(cudaEventRecord(e1, s));
          CHECK_CUDA(cudaEventSynchronize(e1));
          CHECK_CUDA(cudaEventElapsedTime(&ms, e0, e1));
          const double us = 1e3 * ms / reps;
          printf("  %-5d %-3d %-6d %-6s %12.2f %12.4f %12.3e\n", N, dim, nb, tpt ? (tpt == 1 ? "1" : "2") : "auto", us,
                 us / nb, (double)nb * N * N / (us * 1e-6));
        }
      CHECK_CUDA(cudaEventDestroy(e0));
      CHECK_CUDA(cudaEventDestroy(e1));
      CHECK_CUDA(cudaFree(dR));
      CHECK_CUDA(cudaFree(dV));
      CHECK_OFC(ofcuda_destroy(ctx));
    }
}

int main(int argc, char **argv)
{
  const char *what = argc > 1 ? argv[1] : "all";
  if (!strcmp(what, "oracle")) return check_oracle();
  int ndev = ofcuda_device_count();
  if (ndev < 1) {
    printf("gpu_kernel_bench: no CUDA device found\n");
    return 77;
  }
  cudaDeviceProp prop;
  CHECK_CUDA(cudaGetDeviceProperties(&prop, 0));
  snprintf(gpu_name, sizeof(gpu_name), "%s (sm_%d%d, %d SMs)", prop.name, prop.major, prop.minor,
           prop.multiProcessorCount);
  printf("gpu_kernel_bench: device 0 of %d: %s\n", ndev, gpu_name);
  int nfail = check_oracle();
  if (!strcmp(what, "all") || !strcmp(what, "check")) nfail += run_checks();
  if (!strcmp(what, "all") || !strcmp(what, "latency")) run_latency();
  if (!strcmp(what, "all") || !strcmp(what, "throughput")) run_throughput();
  return nfail ? 1 : 0;
}

/* ofcuda: one fused fp64 kernel for the filament right-hand side V = M(R) F(R) + G R (docs/model.md).
   A block owns a tile of 32 (or 64) target beads of one filament and a range of source beads: it
   computes the elastic forces of its sources in shared memory, each warp sums the RPY interactions of
   one slice of them onto the tile, and a fixed-order reduction (over warps, then over the blocks that
   share the tile) writes V. Host launchers with plain C linkage; see ofcuda.h. */
#include "ofcuda.h"

#include <cuda_runtime.h>
#include <stdlib.h>
#include <string.h>

#define OFC_WARPS   8
#define OFC_THREADS (32 * OFC_WARPS)
#define OFC_ST      512 /* source beads per shared-memory tile: 29 KB in 3-D, under the 48 KB default */
#define OFC_LT      256 /* beads per block of the local-drag kernel */
#define OFC_GRIDY   65535
/* Below this many bytes per array the kernel reads R from and writes V to mapped pinned host memory:
   two PCIe round trips inside the kernel cost less than two copy launches. */
#define OFC_MAPPED_MAX 65536

#define OFC_TRY(call) \
  do { \
    const int ofc_err_ = (int)(call); /* a cudaError_t or one of our own int codes */ \
    if (ofc_err_) return ofc_err_; \
  } while (0)

struct ofcuda_ctx {
  int          N, dim, cap; /* cap: filaments the batch buffers hold */
  int          nsm;
  int          tpt_force, nsplit_force;
  size_t       mapped_max; /* host batches up to this many bytes skip the copies (see ofcuda_velocity) */
  cudaStream_t stream;
  double      *dR, *dV, *hR, *hV;
  double      *mR, *mV; /* device addresses of the mapped pinned buffers hR, hV */
  double      *dpartial;
  size_t       partial_cap; /* doubles */
  unsigned    *dcount;
  size_t       count_cap;
  double      *dS, *hS; /* per-filament stiffness (B/a, H/a) on the device, and what was last uploaded there */
  int          scap, sn;  /* filaments dS holds, filaments uploaded */
};

/* Everything the kernels read besides the arrays, passed by value so a launch needs no copy. */
struct ofc_params {
  int    N, ntile, nsplit, chunk; /* chunk: source beads per split */
  double a, H_a, B_a;
  double d2, d2_6, md2_2;   /* d^2, d^2/6, -d^2/2 */
  double mu0, nearA, nearC; /* overlap branch: A = mu0 - nearA R, C = nearC / R */
  double G[9];
  const double *Gd;    /* the flow gradient in device memory (read at run time: a captured graph's), or NULL: G */
  const double *stiff; /* per filament (B/a, H/a) pairs on the device, or NULL: every filament has B_a, H_a */
};

/* The elastic forces below follow src/filament.c (FilamentForces) operation by operation, with products
   and sums kept apart (the __d*_rn intrinsics are never fused into an FMA) and true divisions. The
   reason is conditioning, not taste: on a nearly unstretched bond a 1-ulp change in l moves H (l - a)
   by eps a / |l - a|, and on a smooth shape F is a discrete fourth derivative that magnifies rounding
   in the bond terms by ~N^2. Computed the same way, F is bitwise the CPU's and the two backends differ
   only by the rounding of the well-conditioned mobility sum. This costs a few divisions per bond. */
template <int DIM>
__device__ __forceinline__ double ofc_dot_rn(const double *x, int xs, const double *y, int ys)
{
  double s = __dmul_rn(x[0], y[0]);
#pragma unroll
  for (int c = 1; c < DIM; c++) s = __dadd_rn(s, __dmul_rn(x[c * xs], y[c * ys]));
  return s;
}

/* Bond gradient g_k = dE/db_k (k in 0..N-2) into g; q is its index in the tile's bond arrays su, sl.
   Stretching first, then the bending pair (k-1, k), then (k, k+1): the CPU's order of accumulation. */
template <int DIM>
__device__ __forceinline__ void ofc_bond_gradient(const ofc_params &p, double B_a, double H_a, int k, int q,
                                                  const double *su, const double *sl, int Q, double *g, int gs)
{
  const double  l = sl[q], s = __dmul_rn(H_a, __dsub_rn(l, p.a));
  const double *u = su + q;
#pragma unroll
  for (int c = 0; c < DIM; c++) g[c * gs] = __dmul_rn(s, u[c * Q]);
  if (k >= 1) {
    const double cp = ofc_dot_rn<DIM>(u, Q, u - 1, Q);
#pragma unroll
    for (int c = 0; c < DIM; c++)
      g[c * gs] = __dadd_rn(g[c * gs], __ddiv_rn(__dmul_rn(-B_a, __dsub_rn(u[c * Q - 1], __dmul_rn(cp, u[c * Q]))), l));
  }
  if (k + 1 <= p.N - 2) {
    const double cn = ofc_dot_rn<DIM>(u + 1, Q, u, Q);
#pragma unroll
    for (int c = 0; c < DIM; c++)
      g[c * gs] = __dadd_rn(g[c * gs], __ddiv_rn(__dmul_rn(-B_a, __dsub_rn(u[c * Q + 1], __dmul_rn(cn, u[c * Q]))), l));
  }
}

/* Forces on beads [t0, t1) of filament Rb into sF[c*st + j-t0], positions into sR[c*(st+4) + j-t0+2].
   F_j = g_j - g_{j-1} needs bonds j-2..j+1, hence the two-bead halo on each side. sF may alias su
   (the unit bond vectors are dead once the gradients sg exist). b: the filament, for its stiffness. Ends synchronised.
 */
template <int DIM>
__device__ void ofc_tile_forces(const ofc_params &p, int b, const double *__restrict__ Rb, int t0, int t1, int st,
                                double *sR, double *su, double *sl, double *sg, double *sF)
{
  const int    P = st + 4, Q = st + 3, S = st + 1, m0 = t0 - 2;
  const int    lo = max(m0, 0), hi = min(t1 + 2, p.N);
  const double B_a = p.stiff ? p.stiff[2 * b] : p.B_a, H_a = p.stiff ? p.stiff[2 * b + 1] : p.H_a;

  /* flat loop so that consecutive threads read consecutive doubles */
  for (int idx = threadIdx.x; idx < (hi - lo) * DIM; idx += blockDim.x) {
    const int j = lo + idx / DIM, c = idx % DIM;
    sR[c * P + j - m0] = Rb[(size_t)lo * DIM + idx];
  }
  __syncthreads();
  for (int k = lo + (int)threadIdx.x; k <= min(t1, p.N - 2); k += blockDim.x) {
    const int q = k - m0;
    double    b[DIM];
#pragma unroll
    for (int c = 0; c < DIM; c++) b[c] = __dsub_rn(sR[c * P + q + 1], sR[c * P + q]);
    const double l = __dsqrt_rn(ofc_dot_rn<DIM>(b, 1, b, 1));
#pragma unroll
    for (int c = 0; c < DIM; c++) su[c * Q + q] = __ddiv_rn(b[c], l);
    sl[q] = l;
  }
  __syncthreads();
  for (int k = max(t0 - 1, 0) + (int)threadIdx.x; k <= min(t1 - 1, p.N - 2); k += blockDim.x)
    ofc_bond_gradient<DIM>(p, B_a, H_a, k, k - m0, su, sl, Q, sg + k - (t0 - 1), S);
  __syncthreads();
  for (int jj = threadIdx.x; jj < t1 - t0; jj += blockDim.x) {
    const int j = t0 + jj;
#pragma unroll
    for (int c = 0; c < DIM; c++) {
      const double g1 = j <= p.N - 2 ? sg[c * S + jj + 1] : 0.0, g0 = j >= 1 ? sg[c * S + jj] : 0.0;
      sF[c * st + jj] = __dsub_rn(g1, g0);
    }
  }
  __syncthreads();
}

/* One RPY interaction of source (xj, fj) onto target xi. The self pair (r = 0) lands in the overlap
   branch with 1/R := 0, which gives exactly the self mobility mu0 I, so no j != i test is needed. */
template <int DIM>
__device__ __forceinline__ void ofc_rpy_pair(const ofc_params &p, const double xi[DIM], const double xj[DIM],
                                             const double fj[DIM], double acc[DIM])
{
  double r[DIM], r2 = 0.0, rf = 0.0;
#pragma unroll
  for (int c = 0; c < DIM; c++) {
    r[c] = xi[c] - xj[c];
    r2   = fma(r[c], r[c], r2);
    rf   = fma(r[c], fj[c], rf);
  }
  double ri = r2 > 0.0 ? rsqrt(r2) : 0.0;
#ifdef OFC_RSQRT_REFINE /* one Newton step, should the device rsqrt prove worse than its documented 1 ulp */
  ri = fma(0.5 * ri, fma(-r2 * ri, ri, 1.0), ri);
#endif
  double A, C;
  if (r2 >= p.d2) {
    const double s = ri * ri;
    A              = ri * fma(p.d2_6, s, 1.0);
    C              = ri * s * fma(p.md2_2, s, 1.0);
  } else {
    A = fma(-p.nearA, r2 * ri, p.mu0);
    C = p.nearC * ri;
  }
  const double cr = C * rf;
#pragma unroll
  for (int c = 0; c < DIM; c++) acc[c] = fma(A, fj[c], fma(cr, r[c], acc[c]));
}

/* Background flow component c at the bead whose coordinates are x[0], x[cs], x[2 cs]: sum_e G[c][e] x_e. */
template <int DIM>
__device__ __forceinline__ double ofc_flow(const ofc_params &p, const double *x, int cs, int c)
{
  double u = 0.0;
#pragma unroll
  for (int e = 0; e < DIM; e++) u = fma(p.Gd ? p.Gd[c * 3 + e] : p.G[c * 3 + e], x[e * cs], u);
  return u;
}

template <int DIM, int TPT>
__global__ void __launch_bounds__(OFC_THREADS)
    ofc_rpy_kernel(const ofc_params p, const double *__restrict__ R, double *__restrict__ V,
                   double *__restrict__ partial, unsigned *__restrict__ count)
{
  constexpr int            TI = 32 * TPT;
  extern __shared__ double smem[];
  __shared__ double        sT[TI * DIM]; /* target positions: read once, also for the flow term */
  __shared__ int           last;
  const int                b    = blockIdx.y;
  const int                tile = blockIdx.x / p.nsplit, split = blockIdx.x - tile * p.nsplit;
  const int                lane = threadIdx.x & 31, warp = threadIdx.x >> 5;
  const int                i0 = tile * TI, ni = min(TI, p.N - i0);
  const double *__restrict__ Rb = R + (size_t)b * p.N * DIM;
  double xi[TPT][DIM], acc[TPT][DIM];

  for (int idx = threadIdx.x; idx < ni * DIM; idx += blockDim.x) sT[idx] = Rb[(size_t)i0 * DIM + idx];
  __syncthreads();
#pragma unroll
  for (int k = 0; k < TPT; k++) {
    const int t = min(32 * k + lane, ni - 1); /* lanes past the end compute a copy and store nothing */
#pragma unroll
    for (int c = 0; c < DIM; c++) {
      xi[k][c]  = sT[t * DIM + c];
      acc[k][c] = 0.0;
    }
  }

  const int js = split * p.chunk, je = min(p.N, js + p.chunk), st = min(p.chunk, OFC_ST);
  double   *sR = smem, *su = sR + DIM * (st + 4), *sl = su + DIM * (st + 3), *sg = sl + (st + 3), *sF = su;
  for (int t0 = js; t0 < je; t0 += st) {
    const int t1 = min(je, t0 + st), nj = t1 - t0;
    ofc_tile_forces<DIM>(p, b, Rb, t0, t1, st, sR, su, sl, sg, sF);
    /* each warp takes a contiguous slice; all lanes read the same source: shared-memory broadcast */
    const int per = (nj + OFC_WARPS - 1) / OFC_WARPS, ja = warp * per, jb = min(nj, ja + per);
#pragma unroll 2
    for (int jj = ja; jj < jb; jj++) {
      double xj[DIM], fj[DIM];
#pragma unroll
      for (int c = 0; c < DIM; c++) {
        xj[c] = sR[c * (st + 4) + jj + 2];
        fj[c] = sF[c * st + jj];
      }
#pragma unroll
      for (int k = 0; k < TPT; k++) ofc_rpy_pair<DIM>(p, xi[k], xj, fj, acc[k]);
    }
    __syncthreads();
  }

  /* warp partial sums, laid out so that the final loop reads and writes consecutive doubles */
  double *red = smem;
#pragma unroll
  for (int k = 0; k < TPT; k++)
#pragma unroll
    for (int c = 0; c < DIM; c++) red[(warp * TI + 32 * k + lane) * DIM + c] = acc[k][c];
  __syncthreads();

  const size_t vo = ((size_t)b * p.N + i0) * DIM;
  if (p.nsplit == 1) {
    for (int idx = threadIdx.x; idx < ni * DIM; idx += blockDim.x) {
      double s = 0.0;
      for (int w = 0; w < OFC_WARPS; w++) s += red[w * TI * DIM + idx];
      V[vo + idx] = s + ofc_flow<DIM>(p, &sT[idx - idx % DIM], 1, idx % DIM);
    }
    return;
  }

  /* Several blocks share this tile: each stores its sum, the last to finish adds them in split order,
     so the result does not depend on which block ran first. */
  const size_t pstride = (size_t)p.N * DIM, po = (size_t)b * p.nsplit * pstride + (size_t)i0 * DIM;
  for (int idx = threadIdx.x; idx < ni * DIM; idx += blockDim.x) {
    double s = 0.0;
    for (int w = 0; w < OFC_WARPS; w++) s += red[w * TI * DIM + idx];
    partial[po + split * pstride + idx] = s;
  }
  __threadfence();
  __syncthreads();
  if (threadIdx.x == 0) last = atomicAdd(&count[(size_t)b * p.ntile + tile], 1u) == (unsigned)(p.nsplit - 1);
  __syncthreads();
  if (!last) return;
  __threadfence();
  for (int idx = threadIdx.x; idx < ni * DIM; idx += blockDim.x) {
    double s = 0.0;
    for (int sp = 0; sp < p.nsplit; sp++) s += __ldcg(&partial[po + sp * pstride + idx]);
    V[vo + idx] = s + ofc_flow<DIM>(p, &sT[idx - idx % DIM], 1, idx % DIM);
  }
  if (threadIdx.x == 0) count[(size_t)b * p.ntile + tile] = 0; /* ready for the next launch */
}

/* Local drag: V = mu0 F + G R, one block per OFC_LT beads. */
template <int DIM>
__global__ void __launch_bounds__(OFC_THREADS)
    ofc_local_kernel(const ofc_params p, const double *__restrict__ R, double *__restrict__ V)
{
  extern __shared__ double smem[];
  const int                b = blockIdx.y, t0 = blockIdx.x * OFC_LT, t1 = min(p.N, t0 + OFC_LT), st = OFC_LT;
  const double *__restrict__ Rb = R + (size_t)b * p.N * DIM;
  double *sR = smem, *su = sR + DIM * (st + 4), *sl = su + DIM * (st + 3), *sg = sl + (st + 3), *sF = su;

  ofc_tile_forces<DIM>(p, b, Rb, t0, t1, st, sR, su, sl, sg, sF);
  for (int idx = threadIdx.x; idx < (t1 - t0) * DIM; idx += blockDim.x) {
    const int jj = idx / DIM, c = idx % DIM;
    V[((size_t)b * p.N + t0) * DIM + idx] = p.mu0 * sF[c * st + jj] + ofc_flow<DIM>(p, &sR[jj + 2], st + 4, c);
  }
}

static size_t ofc_tile_bytes(int dim, int st)
{
  return sizeof(double) *
         (size_t)(dim * (st + 4) + dim * (st + 3) + (st + 3) + dim * (st + 1)); /* sR, su (= sF), sl, sg */
}

extern "C" int ofcuda_device_count(void)
{
  int n = 0;
  if (cudaGetDeviceCount(&n) != cudaSuccess) {
    (void)cudaGetLastError(); /* a missing driver must not poison later calls */
    return 0;
  }
  return n;
}

/* selects the device for the contexts created after it (one MPI rank per GPU: rank mod count) */
extern "C" int ofcuda_set_device(int device)
{
  return (int)cudaSetDevice(device);
}

extern "C" const char *ofcuda_error_string(int code)
{
  const char *step = ofcuda_step_error_string(code); /* the codes of ofcuda_step.cu beyond cudaError_t's range */
  if (step) return step;
  return cudaGetErrorString((cudaError_t)code);
}

static void ofc_free_batch(ofcuda_ctx *c)
{
  cudaFree(c->dR);
  cudaFree(c->dV);
  cudaFreeHost(c->hR);
  cudaFreeHost(c->hV);
  c->dR = c->dV = c->hR = c->hV = c->mR = c->mV = NULL;
  c->cap                                        = 0;
}

static int ofc_reserve_batch(ofcuda_ctx *c, int nb)
{
  if (nb <= c->cap) return 0;
  ofc_free_batch(c);
  const size_t bytes = sizeof(double) * (size_t)nb * c->N * c->dim;
  OFC_TRY(cudaMalloc((void **)&c->dR, bytes));
  OFC_TRY(cudaMalloc((void **)&c->dV, bytes));
  OFC_TRY(cudaHostAlloc((void **)&c->hR, bytes, cudaHostAllocMapped));
  OFC_TRY(cudaHostAlloc((void **)&c->hV, bytes, cudaHostAllocMapped));
  OFC_TRY(cudaHostGetDevicePointer((void **)&c->mR, c->hR, 0));
  OFC_TRY(cudaHostGetDevicePointer((void **)&c->mV, c->hV, 0));
  c->cap = nb;
  return 0;
}

/* The split counters must start at zero; the kernel leaves them at zero after each use. */
static int ofc_reserve_split(ofcuda_ctx *c, size_t npartial, size_t ncount)
{
  if (npartial > c->partial_cap) {
    cudaFree(c->dpartial);
    c->dpartial    = NULL;
    c->partial_cap = 0;
    OFC_TRY(cudaMalloc((void **)&c->dpartial, sizeof(double) * npartial));
    c->partial_cap = npartial;
  }
  if (ncount > c->count_cap) {
    OFC_TRY(cudaDeviceSynchronize()); /* earlier launches, on any stream, may still use the old counters */
    cudaFree(c->dcount);
    c->dcount    = NULL;
    c->count_cap = 0;
    OFC_TRY(cudaMalloc((void **)&c->dcount, sizeof(unsigned) * ncount));
    OFC_TRY(cudaMemsetAsync(c->dcount, 0, sizeof(unsigned) * ncount, c->stream));
    /* zero before a launch on another stream (ofcuda_velocity_device_gptr) */
    OFC_TRY(cudaStreamSynchronize(c->stream));
    c->count_cap = ncount;
  }
  return 0;
}

extern "C" int ofcuda_create(int N, int dim, int max_batch, ofcuda_ctx **ctx)
{
  int dev;
  if (!ctx || N < 3 || (dim != 2 && dim != 3) || max_batch < 1) return (int)cudaErrorInvalidValue;
  *ctx          = NULL;
  ofcuda_ctx *c = (ofcuda_ctx *)calloc(1, sizeof(ofcuda_ctx));
  if (!c) return (int)cudaErrorMemoryAllocation;
  c->N          = N;
  c->dim        = dim;
  c->mapped_max = OFC_MAPPED_MAX;
  int err;
  if ((err = (int)cudaGetDevice(&dev)) ||
      (err = (int)cudaDeviceGetAttribute(&c->nsm, cudaDevAttrMultiProcessorCount, dev)) ||
      (err = (int)cudaStreamCreateWithFlags(&c->stream, cudaStreamNonBlocking)) ||
      (err = ofc_reserve_batch(c, max_batch))) {
    ofcuda_destroy(c);
    return err;
  }
  *ctx = c;
  return 0;
}

extern "C" int ofcuda_destroy(ofcuda_ctx *c)
{
  if (!c) return 0;
  int err = c->stream ? (int)cudaStreamSynchronize(c->stream) : 0;
  ofc_free_batch(c);
  cudaFree(c->dpartial);
  cudaFree(c->dcount);
  cudaFree(c->dS);
  free(c->hS);
  if (c->stream) cudaStreamDestroy(c->stream);
  free(c);
  return err;
}

extern "C" void *ofcuda_stream(ofcuda_ctx *c)
{
  return c ? (void *)c->stream : NULL;
}

extern "C" int ofcuda_synchronize(ofcuda_ctx *c)
{
  if (!c) return (int)cudaErrorInvalidValue;
  OFC_TRY(cudaStreamSynchronize(c->stream));
  return 0;
}

extern "C" int ofcuda_set_tuning(ofcuda_ctx *c, int tpt, int nsplit)
{
  if (!c || tpt < 0 || tpt > 2 || nsplit < 0) return (int)cudaErrorInvalidValue;
  c->tpt_force    = tpt;
  c->nsplit_force = nsplit;
  return 0;
}

extern "C" int ofcuda_set_mapped_max(ofcuda_ctx *c, long bytes)
{
  if (!c) return (int)cudaErrorInvalidValue;
  c->mapped_max = bytes < 0 ? (size_t)OFC_MAPPED_MAX : (size_t)bytes;
  return 0;
}

template <int DIM>
static int ofc_launch(ofcuda_ctx *c, cudaStream_t stream, int nb, const double *dR, const ofc_params &p0, int hydro,
                      double *dV)
{
  ofc_params p = p0;
  if (hydro) {
    const dim3   block(OFC_THREADS);
    const size_t smem = ofc_tile_bytes(DIM, OFC_LT);
    for (int b0 = 0; b0 < nb; b0 += OFC_GRIDY) {
      const dim3 grid((p.N + OFC_LT - 1) / OFC_LT, (unsigned)(nb - b0 < OFC_GRIDY ? nb - b0 : OFC_GRIDY));
      ofc_params pb = p; /* this launch's filaments start at b0 */
      if (pb.stiff) pb.stiff += 2 * (size_t)b0;
      ofc_local_kernel<DIM>
          <<<grid, block, smem, stream>>>(pb, dR + (size_t)b0 * p.N * DIM, dV + (size_t)b0 * p.N * DIM);
      OFC_TRY(cudaGetLastError());
    }
    return 0;
  }

  /* Two targets per thread reuse every shared-memory read twice and halve the per-block force work, but
     halve the number of blocks: use it only when the batch alone fills the machine. */
  int       tpt = c->tpt_force ? c->tpt_force : ((size_t)nb * ((p.N + 63) / 64) >= (size_t)4 * c->nsm ? 2 : 1);
  const int TI  = 32 * tpt;
  p.ntile       = (p.N + TI - 1) / TI;
  /* Few blocks (small batch): split each tile's source sum over blocks, at least 32 sources each (one per lane
     of a warp; on the H100 one N = 256 filament took 11.4 us with 64 and 10.4 us with 32, bench/results/gpu-h100). */
  int nsplit = c->nsplit_force;
  if (!nsplit) {
    const size_t blocks = (size_t)nb * p.ntile, want = (size_t)2 * c->nsm;
    const int    maxs = p.N / 32 > 1 ? p.N / 32 : 1;
    nsplit            = blocks >= want ? 1 : (int)((want + blocks - 1) / blocks);
    if (nsplit > maxs) nsplit = maxs;
  }
  if (nsplit > p.N) nsplit = p.N;
  p.chunk  = (p.N + nsplit - 1) / nsplit;
  p.nsplit = (p.N + p.chunk - 1) / p.chunk; /* no empty splits */
  if (p.nsplit > 1) OFC_TRY(ofc_reserve_split(c, (size_t)nb * p.nsplit * p.N * DIM, (size_t)nb * p.ntile));

  const int    st   = p.chunk < OFC_ST ? p.chunk : OFC_ST;
  const size_t redb = sizeof(double) * (size_t)OFC_WARPS * TI * DIM;
  const size_t smem = ofc_tile_bytes(DIM, st) > redb ? ofc_tile_bytes(DIM, st) : redb;
  const dim3   block(OFC_THREADS);
  for (int b0 = 0; b0 < nb; b0 += OFC_GRIDY) {
    const dim3   grid((unsigned)(p.ntile * p.nsplit), (unsigned)(nb - b0 < OFC_GRIDY ? nb - b0 : OFC_GRIDY));
    const size_t off   = (size_t)b0 * p.N * DIM;
    double      *part  = p.nsplit > 1 ? c->dpartial + (size_t)b0 * p.nsplit * p.N * DIM : NULL;
    unsigned    *count = p.nsplit > 1 ? c->dcount + (size_t)b0 * p.ntile : NULL;
    ofc_params   pb    = p;
    if (pb.stiff) pb.stiff += 2 * (size_t)b0;
    if (tpt == 2) ofc_rpy_kernel<DIM, 2><<<grid, block, smem, stream>>>(pb, dR + off, dV + off, part, count);
    else ofc_rpy_kernel<DIM, 1><<<grid, block, smem, stream>>>(pb, dR + off, dV + off, part, count);
    OFC_TRY(cudaGetLastError());
  }
  return 0;
}

static ofc_params ofc_make_params(const ofcuda_ctx *c, double a, double d, double B, double H, double mu0,
                                  const double G[9])
{
  ofc_params p;
  memset(&p, 0, sizeof(p));
  p.N     = c->N;
  p.a     = a;
  p.H_a   = H / a;
  p.B_a   = B / a;
  p.d2    = d * d;
  p.d2_6  = d * d / 6.0;
  p.md2_2 = -d * d / 2.0;
  p.mu0   = mu0;
  p.nearA = mu0 * 9.0 / (16.0 * d);
  p.nearC = mu0 * 3.0 / (16.0 * d);
  memcpy(p.G, G, sizeof(p.G));
  return p;
}

static int ofc_check_args(const ofcuda_ctx *c, int nb, const void *R, const void *V, const double G[9], double a,
                          double d, int hydro)
{
  return (!c || nb < 1 || !R || !V || !G || (hydro != 0 && hydro != 1) || !(d > 0.0) || !(a > 0.0))
             ? (int)cudaErrorInvalidValue
             : 0;
}

extern "C" int ofcuda_velocity_device(ofcuda_ctx *c, int nb, const double *dR, const double G[9], double a, double d,
                                      double B, double H, double mu0, int hydro, double *dV)
{
  OFC_TRY(ofc_check_args(c, nb, dR, dV, G, a, d, hydro));
  const ofc_params p = ofc_make_params(c, a, d, B, H, mu0, G);
  return c->dim == 2 ? ofc_launch<2>(c, c->stream, nb, dR, p, hydro, dV)
                     : ofc_launch<3>(c, c->stream, nb, dR, p, hydro, dV);
}

extern "C" int ofcuda_velocity_device_gptr(ofcuda_ctx *c, void *stream, int nb, const double *dR, const double *dG,
                                           double a, double d, double B, double H, double mu0, int hydro, double *dV)
{
  const double zero[9] = {0};
  OFC_TRY(ofc_check_args(c, nb, dR, dV, dG, a, d, hydro));
  ofc_params         p  = ofc_make_params(c, a, d, B, H, mu0, zero);
  const cudaStream_t st = (cudaStream_t)stream;
  p.Gd                  = dG;
  return c->dim == 2 ? ofc_launch<2>(c, st, nb, dR, p, hydro, dV) : ofc_launch<3>(c, st, nb, dR, p, hydro, dV);
}

/* Host R in, host V out, through the mapped or the staged buffers; p carries everything else. */
static int ofc_velocity_host(ofcuda_ctx *c, int nb, const double *R, const ofc_params &p, int hydro, double *V)
{
  const size_t bytes = sizeof(double) * (size_t)nb * c->N * c->dim;
  OFC_TRY(ofc_reserve_batch(c, nb));
  memcpy(c->hR, R, bytes);
  if (bytes <= c->mapped_max)
    OFC_TRY(c->dim == 2 ? ofc_launch<2>(c, c->stream, nb, c->mR, p, hydro, c->mV)
                        : ofc_launch<3>(c, c->stream, nb, c->mR, p, hydro, c->mV));
  else { /* pinned staging: the copies run as DMA without the driver's own pageable bounce */
    OFC_TRY(cudaMemcpyAsync(c->dR, c->hR, bytes, cudaMemcpyHostToDevice, c->stream));
    OFC_TRY(c->dim == 2 ? ofc_launch<2>(c, c->stream, nb, c->dR, p, hydro, c->dV)
                        : ofc_launch<3>(c, c->stream, nb, c->dR, p, hydro, c->dV));
    OFC_TRY(cudaMemcpyAsync(c->hV, c->dV, bytes, cudaMemcpyDeviceToHost, c->stream));
  }
  OFC_TRY(cudaStreamSynchronize(c->stream));
  memcpy(V, c->hV, bytes);
  return 0;
}

extern "C" int ofcuda_velocity(ofcuda_ctx *c, int nb, const double *R, const double G[9], double a, double d, double B,
                               double H, double mu0, int hydro, double *V)
{
  OFC_TRY(ofc_check_args(c, nb, R, V, G, a, d, hydro));
  return ofc_velocity_host(c, nb, R, ofc_make_params(c, a, d, B, H, mu0, G), hydro, V);
}

/* The stiffness pairs go to the device only when they changed since the last call (an ensemble keeps its members'
   parameters for its whole run), by a synchronous copy: this is not the per-stage path. */
extern "C" int ofcuda_velocity_stiffness(ofcuda_ctx *c, int nb, const double *R, const double *B, const double *H,
                                         const double G[9], double a, double d, double mu0, int hydro, double *V)
{
  OFC_TRY(ofc_check_args(c, nb, R, V, G, a, d, hydro));
  if (!B || !H) return (int)cudaErrorInvalidValue;
  ofc_params p = ofc_make_params(c, a, d, B[0], H[0], mu0, G);
  if (nb > c->scap) {
    cudaFree(c->dS);
    free(c->hS);
    c->dS = c->hS = NULL;
    c->scap = c->sn = 0;
    OFC_TRY(cudaMalloc((void **)&c->dS, sizeof(double) * 2 * (size_t)nb));
    if (!(c->hS = (double *)malloc(sizeof(double) * 2 * (size_t)nb))) return (int)cudaErrorMemoryAllocation;
    c->scap = nb;
  }
  int same = nb == c->sn;
  for (int b = 0; b < nb && same; b++) same = c->hS[2 * b] == B[b] / a && c->hS[2 * b + 1] == H[b] / a;
  if (!same) {
    for (int b = 0; b < nb; b++) { /* the same divisions as B_a, H_a of ofc_make_params and the CPU's kb, ks */
      c->hS[2 * b]     = B[b] / a;
      c->hS[2 * b + 1] = H[b] / a;
    }
    OFC_TRY(cudaStreamSynchronize(c->stream));
    OFC_TRY(cudaMemcpy(c->dS, c->hS, sizeof(double) * 2 * (size_t)nb, cudaMemcpyHostToDevice));
    c->sn = nb;
  }
  p.stiff = c->dS;
  return ofc_velocity_host(c, nb, R, p, hydro, V);
}

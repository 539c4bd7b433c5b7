/* ofcuda: fused fp64 CUDA right-hand side V = M(R) F(R) + G R for a batch of bead-spring filaments
   (forces, Rotne-Prager-Yamakawa mobility with the overlap branch, linear background flow).
   Plain C interface with no PETSc or MPI types; every entry returns 0 or a cudaError_t code.
   Layout: R[b][i][c] contiguous doubles, b < nb filaments, i < N beads, c < dim (2 or 3). */
#pragma once

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ofcuda_ctx ofcuda_ctx;

/* Number of usable CUDA devices; 0 without a device or a driver. Never aborts. */
int ofcuda_device_count(void);
int ofcuda_set_device(int device);

/* Allocates the persistent device and pinned host buffers for batches of up to max_batch filaments. */
int ofcuda_create(int N, int dim, int max_batch, ofcuda_ctx **ctx);

/* Host arrays in and out (R and V hold nb*N*dim doubles); blocks until V is written. hydro: 0 = RPY,
   1 = local drag (self term only). G is the row-major 3x3 flow gradient, U0 = G R on the dim x dim
   block. Buffers grow when nb exceeds the current capacity. */
int ofcuda_velocity(ofcuda_ctx *ctx, int nb, const double *R, const double G[9], double a, double d, double B, double H, double mu0, int hydro, double *V);

/* Same on device pointers, enqueued on the context's stream without waiting (for benchmarks and for
   callers that keep their state on the device). */
int ofcuda_velocity_device(ofcuda_ctx *ctx, int nb, const double *dR, const double G[9], double a, double d, double B, double H, double mu0, int hydro, double *dV);

/* The context's cudaStream_t, as void* so that C callers need no CUDA header; and a wait on it. */
void *ofcuda_stream(ofcuda_ctx *ctx);
int   ofcuda_synchronize(ofcuda_ctx *ctx);

/* Benchmark hooks. set_tuning forces the targets per thread (1 or 2) and the number of blocks that share
   one target tile's source sum (0: automatic; results change at rounding level only). set_mapped_max
   sets the largest array, in bytes, that ofcuda_velocity leaves in mapped host memory instead of
   copying (0: always copy; negative: the default). */
int ofcuda_set_tuning(ofcuda_ctx *ctx, int targets_per_thread, int nsplit);
int ofcuda_set_mapped_max(ofcuda_ctx *ctx, long bytes);

int ofcuda_destroy(ofcuda_ctx *ctx);

/* Text of a code returned by the functions above. */
const char *ofcuda_error_string(int code);

#ifdef __cplusplus
}
#endif

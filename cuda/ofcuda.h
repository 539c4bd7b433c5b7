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
int ofcuda_velocity(ofcuda_ctx *ctx, int nb, const double *R, const double G[9], double a, double d, double B, double H,
                    double mu0, int hydro, double *V);

/* Same for a batch whose filaments differ in stiffness (an ensemble of points of a parameter sweep): filament b has
   bending B[b] and stretching H[b]; everything else is shared. */
int ofcuda_velocity_stiffness(ofcuda_ctx *ctx, int nb, const double *R, const double *B, const double *H,
                              const double G[9], double a, double d, double mu0, int hydro, double *V);

/* Same on device pointers, enqueued on the context's stream without waiting (for benchmarks and for
   callers that keep their state on the device). */
int ofcuda_velocity_device(ofcuda_ctx *ctx, int nb, const double *dR, const double G[9], double a, double d, double B,
                           double H, double mu0, int hydro, double *dV);

/* The same, enqueued on the given stream (a cudaStream_t as void*) instead of the context's, with the flow gradient G
   read from device memory dG (9 doubles) when the kernel runs, not when it is enqueued: for the resident stages of
   ofcuda_step_stages, whose launches run on the step's stream and are captured in a CUDA graph that is replayed with
   other G. */
int ofcuda_velocity_device_gptr(ofcuda_ctx *ctx, void *stream, int nb, const double *dR, const double *dG, double a,
                                double d, double B, double H, double mu0, int hydro, double *dV);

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

/* Text of a code returned by the functions above or below. */
const char *ofcuda_error_string(int code);

/* The implicit step's linear algebra on the device for one filament (cuda/ofcuda_step.cu): the matrix
   P = shift I - J of order n = N dim + 1 (positions and the time tau), J = d(V, 1)/d(R, tau) the Jacobian of the
   autonomous system, column-major with leading dimension n, exactly as the CPU integrator's IJacobian; assembled on
   the device and solved there. Host inputs of assemble: R and the forces F (N dim), band = dF/dR in the CPU's band
   storage (N x 5 blocks of 3 x 3, FilamentForceJacobianBand; NULL: built by the object, see set_elastic), dGR = (dG/dt)
   R (N dim), G the flow gradient; hydro as above. get_matrix copies the assembled P to the host, for tests. factor
   prepares the solves for the assembled P and sets *singular when P has no usable inverse. solve: x = P^{-1} b, host
   arrays of n. Two solvers (set_solver):
   - OFCUDA_STEP_LU: cuSOLVER getrf once per factor, getrs per solve. A getrs of one vector is latency-bound
     (~160 us at n = 513 on an H100), as is a getrf (~1.2 ms).
   - OFCUDA_STEP_INVERSE: an explicit approximate inverse X of P kept from step to step. factor measures
     E = I - P X (one GEMM, ||E||_F to the host), applies Newton-Schulz updates X <- X + X E (E -> E^2, one GEMM
     each and one more to square E) until ||E||_F^(2^k) <= 1e-8 (at most 3), and rebuilds X from an LU only when
     ||E||_F >= 1/2 and, measured, ||E^2||_F >= 1/2 too. A solve is x = X b plus corrections x += X (b - P x), every
     one two matrix-vector products, until the residual's backward error ||b - P x|| / (||P||_F ||x|| + ||b||) is
     <= tol; that final residual is computed and checked on every solve, so a solve is as accurate as the LU's or
     falls back to the LU. Both keep the error control of the step unchanged. */
typedef struct ofcuda_step ofcuda_step;

enum { OFCUDA_STEP_LU = 0, OFCUDA_STEP_INVERSE = 1 };

/* what the solver did since create (or the last set_solver) */
typedef struct {
  long   factors, fresh, updates; /* factor calls; inverses built from an LU; Newton-Schulz updates */
  long   steps, redone;           /* steps whose stages ran resident (ofcuda_step_stages); of them, handed back */
  long   graphs;                  /* CUDA graphs captured for them */
  int    graph_error;             /* the error that turned the graphs off (0: none) */
  long   solves, corrections;     /* solves; corrections x += X r over all solves (the inverse solver) */
  long   late, fallbacks;         /* solves that needed corrections beyond the planned ones; solves done by the LU */
  long   rescued;                 /* factors with ||E||_F >= 1/2 whose ||E^2||_F was below it: updated, not rebuilt */
  double emax, bemax;             /* largest ||I - P X||_F seen at a factor; largest accepted backward error */
} ofcuda_step_stats;

int         ofcuda_step_create(int N, int dim, ofcuda_step **s);
/* The same object with every array on the host: BLAS and LAPACK in place of cuBLAS and cuSOLVER, the assembly by
   the kernels' own per-block code, the same solver logic; for machines without a GPU (tests, and the integrator's
   -integ_jacobian_emulate). */
int ofcuda_step_create_host(int N, int dim, ofcuda_step **s);
/* solver: OFCUDA_STEP_LU or OFCUDA_STEP_INVERSE (backward error 1e-14); resets the statistics and forgets the
   inverse */
int         ofcuda_step_set_solver(ofcuda_step *s, int solver);
int         ofcuda_step_get_stats(ofcuda_step *s, ofcuda_step_stats *st);
int ofcuda_step_assemble(ofcuda_step *s, const double *R, const double *F, const double *band, const double *dGR,
                         const double G[9], double d, double mu0, int hydro, double shift);
int         ofcuda_step_get_matrix(ofcuda_step *s, double *P);
/* The elastic constants (bond length a, bending B, stretching H) with which assemble builds the force band itself
   when it is given band = NULL: on the device, by one kernel, with no band to send. */
int         ofcuda_step_set_elastic(ofcuda_step *s, double a, double B, double H);
int         ofcuda_step_factor(ofcuda_step *s, int *singular);
int         ofcuda_step_solve(ofcuda_step *s, const double *b, double *x);
/* The same in two halves, so that several steps (each on its own stream) work at once: _start enqueues and returns,
   _finish waits and reports (each _start must be finished before the step's next call); factor = factor_start +
   factor_finish, solve = solve_start + solve_finish. */
int         ofcuda_step_factor_start(ofcuda_step *s);
int         ofcuda_step_factor_finish(ofcuda_step *s, int *singular);
int         ofcuda_step_solve_start(ofcuda_step *s, const double *b);
int         ofcuda_step_solve_finish(ofcuda_step *s, double *x);
/* All stages of one Rosenbrock step in the transformed form (src/rodas5p.c) with the assembled and factored P of
   the inverse solver, resident: the stage arguments, right-hand sides, solves and their residuals stay in the
   object's memory (the device's, or the host's for an object of ofcuda_step_create_host), and a step moves X0 in and
   X1 and the last stage's increment out, one wait. Stage i:
     Y_i = X0 + sum_{j<i} a_ij u_j,  b_i = (V(Y_i), 1) + sum_{j<i} (C_ij / h) u_j,  u_i = P^{-1} b_i,
   X1 = X0 + sum_j m_j u_j; a, C row-major stages x stages, stages <= 8. Each solve is x = X b plus as many
   corrections x += X (b - P x) as the last steps needed, and every final residual is checked at the end of the step
   against the bound of ofcuda_step_solve (backward error 1e-14). The velocity: on the device the velocity kernel of
   set_velocity; on the host rhs(ctx, i, tau_i, Y, V), which writes V(Y)'s first n - 1 entries (the positions'
   velocity at time tau_i) into V and returns 0 or a code of its own, which the step returns. *ok = 1: X1 and ulast
   are the step's; 0: a solve missed the bound, or X is not usable for this P (the inverse was not kept, the LU
   serves it), and the caller does this step by solves (ofcuda_step_solve), which correct on or fall back to the LU. */
typedef int (*ofcuda_step_rhs)(void *ctx, int stage, double tau, const double *Y, double *V);
/* The device velocity of the resident stages: the kernel of vel with these parameters and the flow gradient at each
   stage's time from grad(gctx, tau, G) (NULL vel on the host, where rhs serves). Each step's whole sequence is one
   CUDA graph (captured once for each number of planned corrections, replayed with that step's X0, h and gradients in
   a parameter block), unless graph is 0. */
int         ofcuda_step_set_velocity(ofcuda_step *s, ofcuda_ctx *vel, double a, double d, double B, double H,
                                     double mu0, int hydro, int (*grad)(void *gctx, double tau, double G[9]),
                                     void *gctx, int graph);
int         ofcuda_step_stages(ofcuda_step *s, int stages, const double *a, const double *C, const double *m, double h,
                               const double *X0, ofcuda_step_rhs rhs, void *ctx, double *X1, double *ulast, int *ok);
/* The block tangent of one Rosenbrock step (src/tangent.c; filament_cuda.c drives it): k directions T (n x k,
   column-major) and the stage tangents U_i stay in the object's memory, so that a step of the tangent moves only
   the base step's vectors. With P the last assembled matrix:
     block_set, block_get   T from and to the host (set also sizes the block: k columns, stages U_i)
     block_factor           W = P, LU-factored into the block's own copy: later assemblies leave it
     block_solve1           x = W^{-1} b, one host vector (the base step's stage)
     block_stage            Y = T + sum_{j<i} a_j U_j,  U_i = sum_{j<i} c_j U_j + alpha P Y
     block_keep             K = P, kept for a difference with the next assembly
     block_diff             K = alpha (K - P),  U_i += K T
     block_stage_solve      U_i = W^{-1} U_i (one getrs with k right-hand sides)
     block_advance          T += sum_i m_i U_i */
int ofcuda_step_block_set(ofcuda_step *s, int k, int stages, const double *T);
int ofcuda_step_block_get(ofcuda_step *s, int k, double *T);
int ofcuda_step_block_factor(ofcuda_step *s, int *singular);
int ofcuda_step_block_solve1(ofcuda_step *s, const double *b, double *x);
int ofcuda_step_block_stage(ofcuda_step *s, int i, int k, const double *a, const double *c, double alpha);
int ofcuda_step_block_keep(ofcuda_step *s);
int ofcuda_step_block_diff(ofcuda_step *s, int i, int k, double alpha);
int ofcuda_step_block_stage_solve(ofcuda_step *s, int i, int k);
int ofcuda_step_block_advance(ofcuda_step *s, int stages, int k, const double *m);
int         ofcuda_step_destroy(ofcuda_step *s);
const char *ofcuda_step_error_string(int code); /* NULL for a code that is not ofcuda_step's */

#ifdef __cplusplus
}
#endif

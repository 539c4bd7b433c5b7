/* lu_precision.c: issue #2, what a single-precision LU could save at N = 256 (n = 513): dgetrf and sgetrf (each with
   the copy or conversion of the matrix that it needs), dgemv (one refinement residual b - A x) and one sgetrs/dgetrs
   solve, averaged over 200 (factorizations) or 2000 (the rest) repetitions on a diagonally dominant random matrix;
   and dgemm of order n, the BLAS's peak, against which the LU's 2/3 n^3 flops give its floor.
   Every vector is initialized and reset before each timed call, so no NaN or denormal enters the timings.
   build and run: gcc -O2 bench/lu_precision.c -o lu_precision -llapack -lblas && ./lu_precision 513 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

void dgetrf_(int *, int *, double *, int *, int *, int *);
void sgetrf_(int *, int *, float *, int *, int *, int *);
void dgetrs_(char *, int *, int *, double *, int *, int *, double *, int *, int *);
void sgetrs_(char *, int *, int *, float *, int *, int *, float *, int *, int *);
void dgemv_(char *, int *, int *, double *, double *, int *, double *, int *, double *, double *, int *);
void dgemm_(char *, char *, int *, int *, int *, double *, double *, int *, double *, int *, double *, double *, int *);

static double now(void)
{
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char **argv)
{
  int     n = argc > 1 ? atoi(argv[1]) : 513, reps = 200, info, one = 1;
  char    notrans = 'N';
  double  minus1 = -1, plus1 = 1, t;
  double *A = malloc(sizeof(double) * n * n), *W = malloc(sizeof(double) * n * n);
  double *b0 = malloc(sizeof(double) * n), *b = malloc(sizeof(double) * n), *x = malloc(sizeof(double) * n);
  float  *F = malloc(sizeof(float) * n * n), *fb = malloc(sizeof(float) * n);
  int    *ipd = malloc(sizeof(int) * n), *ips = malloc(sizeof(int) * n);

  srand(1);
  for (int i = 0; i < n * n; i++) A[i] = rand() / (double)RAND_MAX - 0.5;
  for (int i = 0; i < n; i++) A[i + i * n] += n;
  for (int i = 0; i < n; i++) {
    b0[i] = rand() / (double)RAND_MAX - 0.5;
    x[i]  = rand() / (double)RAND_MAX - 0.5;
  }

  t = now();
  for (int r = 0; r < reps; r++) {
    memcpy(W, A, sizeof(double) * n * n);
    dgetrf_(&n, &n, W, &n, ipd, &info);
  }
  printf("dgetrf+copy %.3f ms\n", (now() - t) / reps * 1e3);
  t = now();
  for (int r = 0; r < reps; r++) {
    for (int i = 0; i < n * n; i++) F[i] = (float)A[i];
    sgetrf_(&n, &n, F, &n, ips, &info);
  }
  printf("sgetrf+convert %.3f ms\n", (now() - t) / reps * 1e3);
  {
    double *C = malloc(sizeof(double) * n * n), zero = 0, dt;
    t = now();
    for (int r = 0; r < reps / 4; r++) dgemm_(&notrans, &notrans, &n, &n, &n, &plus1, A, &n, W, &n, &zero, C, &n);
    dt = (now() - t) / (reps / 4);
    printf("dgemm %.3f ms (%.1f GFlop/s; at that rate the LU would take %.3f ms)\n", dt * 1e3,
           2.0 * n * n * n / dt * 1e-9, dt / 3 * 1e3);
    free(C);
  }

  reps *= 10;
  t = now();
  for (int r = 0; r < reps; r++) {
    memcpy(b, b0, sizeof(double) * n);
    dgemv_(&notrans, &n, &n, &minus1, A, &n, x, &one, &plus1, b, &one);
  }
  printf("dgemv %.4f ms\n", (now() - t) / reps * 1e3);
  t = now();
  for (int r = 0; r < reps; r++) {
    for (int i = 0; i < n; i++) fb[i] = (float)b0[i];
    sgetrs_(&notrans, &n, &one, F, &n, ips, fb, &n, &info);
  }
  printf("sgetrs %.4f ms\n", (now() - t) / reps * 1e3);
  t = now();
  for (int r = 0; r < reps; r++) {
    memcpy(b, b0, sizeof(double) * n);
    dgetrs_(&notrans, &n, &one, W, &n, ipd, b, &n, &info);
  }
  printf("dgetrs %.4f ms\n", (now() - t) / reps * 1e3);
  free(A), free(W), free(b0), free(b), free(x), free(F), free(fb), free(ipd), free(ips);
  return 0;
}

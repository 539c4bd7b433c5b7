/* The tangent of a recorded step sequence: d R1 / d R0 applied to k directions at once, for the Rodas5P steps that
   IntegratorIntegrate() took. The discrete tangent of the Rosenbrock step with its size h fixed, differentiated
   through every stage (the variational equations as the method itself integrates them), so it is the derivative of
   the frozen replay exactly, not a new approximation of it. With W = I/(h gamma) - J(X0), J = dV/dX,
     W u_i = V(Y_i) + sum_{j<i} (C_ij/h) u_j,     Y_i = X0 + sum_{j<i} a_ij u_j,     X1 = X0 + sum_j m_j u_j,
   its derivative along dX0 is
     W du_i = J(Y_i) dY_i + sum_{j<i} (C_ij/h) du_j + K_i dX0,     dY_i = dX0 + sum_{j<i} a_ij du_j,
   with K_i dX0 = (dJ/dX [dX0]) u_i = (d/ds J(X0 + s u_i)) dX0 (the second derivative is symmetric). K_i is the
   central difference of two exact Jacobians along the fixed direction u_i, so the product stays linear in dX0. Its
   step, 3e-3 bond lengths, balances the difference's truncation against its rounding: J is stiff (large entries that
   cancel in the difference), and a step of 1e-5 bond lengths left a 5e-5 relative error in the products at N = 64,
   3e-3 leaves ~1e-7 there (tests/test_tangent.c). An analytic second derivative of the velocity would remove it.
   Each stage costs three dense Jacobians and, for the k directions, two matrix products and one LU solve
   with k right-hand sides (BLAS3): cheap per direction for a block (the whole monodromy), not for one product.
   Written by hand because PETSc 3.18's TSForward covers RK and Theta methods only, not Rosenbrock ones. */
#include <integrator.h>
#include <petscblaslapack.h>
#include <private/integratorimpl.h>

#define TANGENT_MAX_STAGES 8

typedef struct {
  PetscInt      nx, k, s;
  PetscReal     gamma, a[TANGENT_MAX_STAGES * TANGENT_MAX_STAGES], C[TANGENT_MAX_STAGES * TANGENT_MAX_STAGES];
  PetscReal     m[TANGENT_MAX_STAGES];
  PetscReal    *W, *J, *Jp, *Jm; /* nx^2 each: the step matrix (LU-factored), a stage Jacobian, the two K_i sides */
  PetscBLASInt *piv;
  PetscReal    *x, *y, *v, *u;  /* state, stage argument, stage velocity (nx each), stage increments (s nx) */
  PetscReal    *dx, *dy, *du;    /* tangents: nx k, nx k, s nx k (column-major, leading dimension nx) */
} Tangent;

static PetscErrorCode TangentCreate(Integrator in, PetscInt k, Tangent *t)
{
  PetscFunctionBeginUser;
  PetscCall(PetscMemzero(t, sizeof(*t)));
  PetscCall(IntegratorGetStateSize(in, &t->nx));
  PetscCall(IntegratorRodas5PTableau(&t->s, &t->gamma, t->a, t->C, t->m));
  t->k = k;
  PetscCall(PetscMalloc4(t->nx * t->nx, &t->W, t->nx * t->nx, &t->J, t->nx * t->nx, &t->Jp, t->nx * t->nx, &t->Jm));
  PetscCall(PetscMalloc5(t->nx, &t->piv, t->nx, &t->x, t->nx, &t->y, t->nx, &t->v, t->s * t->nx, &t->u));
  PetscCall(PetscMalloc3(t->nx * k, &t->dx, t->nx * k, &t->dy, t->s * t->nx * k, &t->du));
  PetscFunctionReturn(0);
}

static PetscErrorCode TangentDestroy(Tangent *t)
{
  PetscFunctionBeginUser;
  PetscCall(PetscFree4(t->W, t->J, t->Jp, t->Jm));
  PetscCall(PetscFree5(t->piv, t->x, t->y, t->v, t->u));
  PetscCall(PetscFree3(t->dx, t->dy, t->du));
  PetscFunctionReturn(0);
}

/* C (nx x k) += alpha A (nx x nx) B (nx x k), column-major */
static PetscErrorCode Gemm(PetscInt nx, PetscInt k, PetscReal alpha, const PetscReal *A, const PetscReal *B, PetscReal *C)
{
  PetscBLASInt bn, bk;
  PetscReal    one = 1;

  PetscFunctionBeginUser;
  PetscCall(PetscBLASIntCast(nx, &bn));
  PetscCall(PetscBLASIntCast(k, &bk));
  PetscCallBLAS("BLASgemm", BLASgemm_("N", "N", &bn, &bk, &bn, &alpha, (PetscReal *)A, &bn, (PetscReal *)B, &bn, &one, C, &bn));
  PetscFunctionReturn(0);
}

/* One step of size h from t->x with tangents t->dx: both advanced in place */
static PetscErrorCode TangentStep(Integrator in, Tangent *t, PetscReal h)
{
  const PetscInt nx = t->nx, k = t->k, s = t->s;
  PetscBLASInt   bn, bk, bone = 1, info;
  PetscReal      shift = 1 / (h * t->gamma);

  PetscFunctionBeginUser;
  PetscCall(PetscBLASIntCast(nx, &bn));
  PetscCall(PetscBLASIntCast(k, &bk));
  PetscCall(IntegratorStateJacobian(in, t->x, t->W)); /* W = shift I - J(X0), factored */
  for (PetscInt c = 0; c < nx * nx; c++) t->W[c] = -t->W[c];
  for (PetscInt c = 0; c < nx; c++) t->W[c * nx + c] += shift;
  PetscCallBLAS("LAPACKgetrf", LAPACKgetrf_(&bn, &bn, t->W, &bn, t->piv, &info));
  PetscCheck(!info, PETSC_COMM_SELF, PETSC_ERR_MAT_LU_ZRPVT, "the tangent's step matrix is singular (LAPACK getrf info %d)", (int)info);
  for (PetscInt i = 0; i < s; i++) {
    PetscReal *ui = &t->u[i * nx], *dui = &t->du[i * nx * k], unrm = 0, tau;

    /* the stage of the base step, as TSStep_Rodas5P takes it */
    PetscCall(PetscArraycpy(t->y, t->x, nx));
    for (PetscInt j = 0; j < i; j++)
      if (t->a[i * s + j] != 0)
        for (PetscInt c = 0; c < nx; c++) t->y[c] += t->a[i * s + j] * t->u[j * nx + c];
    PetscCall(IntegratorStateFunction(in, t->y, t->v));
    for (PetscInt c = 0; c < nx; c++) ui[c] = t->v[c];
    for (PetscInt j = 0; j < i; j++)
      for (PetscInt c = 0; c < nx; c++) ui[c] += t->C[i * s + j] / h * t->u[j * nx + c];
    PetscCallBLAS("LAPACKgetrs", LAPACKgetrs_("N", &bn, &bone, t->W, &bn, t->piv, ui, &bn, &info));

    /* its tangent: dY_i, then W du_i = J(Y_i) dY_i + sum_j (C_ij/h) du_j + K_i dX0 */
    PetscCall(PetscArraycpy(t->dy, t->dx, nx * k));
    for (PetscInt j = 0; j < i; j++)
      if (t->a[i * s + j] != 0)
        for (PetscInt c = 0; c < nx * k; c++) t->dy[c] += t->a[i * s + j] * t->du[j * nx * k + c];
    for (PetscInt c = 0; c < nx * k; c++) dui[c] = 0;
    for (PetscInt j = 0; j < i; j++)
      for (PetscInt c = 0; c < nx * k; c++) dui[c] += t->C[i * s + j] / h * t->du[j * nx * k + c];
    PetscCall(IntegratorStateJacobian(in, t->y, t->J));
    PetscCall(Gemm(nx, k, 1, t->J, t->dy, dui));
    for (PetscInt c = 0; c < nx; c++) unrm = PetscMax(unrm, PetscAbsReal(ui[c]));
    if (unrm > 0) {
      Filament  fil;
      PetscReal a, d;
      PetscCall(IntegratorGetFilament(in, &fil));
      PetscCall(FilamentGetGeometry(fil, &a, &d));
      tau = 3e-3 * a / unrm;
      for (PetscInt c = 0; c < nx; c++) t->y[c] = t->x[c] + tau * ui[c];
      PetscCall(IntegratorStateJacobian(in, t->y, t->Jp));
      for (PetscInt c = 0; c < nx; c++) t->y[c] = t->x[c] - tau * ui[c];
      PetscCall(IntegratorStateJacobian(in, t->y, t->Jm));
      for (PetscInt c = 0; c < nx * nx; c++) t->Jp[c] = (t->Jp[c] - t->Jm[c]) / (2 * tau);
      PetscCall(Gemm(nx, k, 1, t->Jp, t->dx, dui));
    }
    PetscCallBLAS("LAPACKgetrs", LAPACKgetrs_("N", &bn, &bk, t->W, &bn, t->piv, dui, &bn, &info));
  }
  for (PetscInt i = 0; i < s; i++) {
    for (PetscInt c = 0; c < nx; c++) t->x[c] += t->m[i] * t->u[i * nx + c];
    for (PetscInt c = 0; c < nx * k; c++) t->dx[c] += t->m[i] * t->du[i * nx * k + c];
  }
  PetscFunctionReturn(0);
}

/* The replay of the step sizes h[0..n-1] from (t0, R0), as IntegratorIntegrateSteps() takes it, with the tangents
   dR0 (n_fil x k, column-major: k directions in lab positions) carried to dR1. R1 may be NULL. Rodas5P only. */
PetscErrorCode IntegratorTangentSteps(Integrator in, PetscReal t0, PetscReal t1, PetscInt nsteps, const PetscReal h[], const PetscReal R0[], PetscInt k, const PetscReal dR0[], PetscReal R1[], PetscReal dR1[])
{
  Tangent         t;
  Filament        fil;
  PetscInt        n;
  IntegratorFrame frame;
  PetscBool       ok;
  char            why[256];

  PetscFunctionBeginUser;
  PetscCall(IntegratorTangentSupported(in, &ok, why, sizeof(why)));
  PetscCheck(ok, PETSC_COMM_SELF, PETSC_ERR_SUP, "the tangent of the map: %s", why);
  PetscCheck(nsteps > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "IntegratorTangentSteps(): no steps to replay");
  (void)t1;
  PetscCall(IntegratorGetFilament(in, &fil));
  PetscCall(FilamentGetStateSize(fil, &n));
  PetscCall(IntegratorGetFrame(in, &frame));
  PetscCall(TangentCreate(in, k, &t));
  /* the TS state: (R, tau) or, corotating, (r, tau, theta) with the frame on the lab's at the start */
  PetscCall(PetscArrayzero(t.x, t.nx));
  PetscCall(PetscArraycpy(t.x, R0, n));
  t.x[n] = t0;
  PetscCall(PetscArrayzero(t.dx, t.nx * k));
  for (PetscInt j = 0; j < k; j++) PetscCall(PetscArraycpy(&t.dx[j * t.nx], &dR0[j * n], n));
  for (PetscInt q = 0; q < nsteps; q++) PetscCall(TangentStep(in, &t, h[q]));
  /* back to lab positions: R = Q(theta) r, dR = Q dr + Q' r dtheta */
  if (frame == INTEGRATOR_FRAME_COROTATING) {
    const PetscInt  N = n / 2;
    const PetscReal c = PetscCosReal(t.x[n + 1]), sn = PetscSinReal(t.x[n + 1]);
    for (PetscInt j = 0; j < k; j++) {
      const PetscReal *dx = &t.dx[j * t.nx], dth = dx[n + 1];
      for (PetscInt i = 0; i < N; i++) {
        const PetscReal rx = t.x[2 * i], ry = t.x[2 * i + 1];
        dR1[j * n + 2 * i]     = c * dx[2 * i] - sn * dx[2 * i + 1] + (-sn * rx - c * ry) * dth;
        dR1[j * n + 2 * i + 1] = sn * dx[2 * i] + c * dx[2 * i + 1] + (c * rx - sn * ry) * dth;
      }
    }
    if (R1)
      for (PetscInt i = 0; i < N; i++) {
        const PetscReal rx = t.x[2 * i], ry = t.x[2 * i + 1];
        R1[2 * i]     = c * rx - sn * ry;
        R1[2 * i + 1] = sn * rx + c * ry;
      }
  } else {
    for (PetscInt j = 0; j < k; j++) PetscCall(PetscArraycpy(&dR1[j * n], &t.dx[j * t.nx], n));
    if (R1) PetscCall(PetscArraycpy(R1, t.x, n));
  }
  PetscCall(TangentDestroy(&t));
  PetscFunctionReturn(0);
}

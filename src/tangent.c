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
#define TANGENT_K_STEP     3e-3 /* K_i's central-difference step, bond lengths over the direction's largest entry */

typedef struct {
  PetscInt      nx, k, s;
  PetscReal     gamma, a[TANGENT_MAX_STAGES * TANGENT_MAX_STAGES], C[TANGENT_MAX_STAGES * TANGENT_MAX_STAGES];
  PetscReal     m[TANGENT_MAX_STAGES];
  PetscReal    *W, *J, *Jp, *Jm; /* nx^2 each: the step matrix (LU-factored), a stage Jacobian, the two K_i sides */
  PetscBLASInt *piv;
  PetscReal    *x, *y, *v, *u; /* state, stage argument, stage velocity (nx each), stage increments (s nx) */
  PetscReal    *dx, *dy, *du;  /* tangents: nx k, nx k, s nx k (column-major, leading dimension nx) */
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
static PetscErrorCode Gemm(PetscInt nx, PetscInt k, PetscReal alpha, const PetscReal *A, const PetscReal *B,
                           PetscReal *C)
{
  PetscBLASInt bn, bk;
  PetscReal    one = 1;

  PetscFunctionBeginUser;
  PetscCall(PetscBLASIntCast(nx, &bn));
  PetscCall(PetscBLASIntCast(k, &bk));
  PetscCallBLAS("BLASgemm",
                BLASgemm_("N", "N", &bn, &bk, &bn, &alpha, (PetscReal *)A, &bn, (PetscReal *)B, &bn, &one, C, &bn));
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
  PetscCheck(!info, PETSC_COMM_SELF, PETSC_ERR_MAT_LU_ZRPVT,
             "the tangent's step matrix is singular (LAPACK getrf info %d)", (int)info);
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
      tau = TANGENT_K_STEP * a / unrm;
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

/* Lab positions and their tangents <-> the TS state: (R, tau) or, corotating, (r, tau, theta) with the frame on the
   lab's at the start, so r = R, theta = 0 there; at the end R = Q(theta) r, dR = Q dr + Q' r dtheta. */
static void StateFromPositions(PetscInt n, PetscInt nx, PetscReal t0, const PetscReal R0[], PetscInt k,
                               const PetscReal dR0[], PetscReal x[], PetscReal dx[])
{
  for (PetscInt c = 0; c < nx; c++) x[c] = 0;
  for (PetscInt c = 0; c < n; c++) x[c] = R0[c];
  x[n] = t0;
  for (PetscInt j = 0; j < k; j++) {
    for (PetscInt c = 0; c < nx; c++) dx[j * nx + c] = 0;
    for (PetscInt c = 0; c < n; c++) dx[j * nx + c] = dR0[j * n + c];
  }
}

static void PositionsFromState(IntegratorFrame frame, PetscInt n, PetscInt nx, const PetscReal x[], PetscInt k,
                               const PetscReal dx[], PetscReal R1[], PetscReal dR1[])
{
  if (frame == INTEGRATOR_FRAME_COROTATING) {
    const PetscInt  N = n / 2;
    const PetscReal c = PetscCosReal(x[n + 1]), sn = PetscSinReal(x[n + 1]);
    for (PetscInt j = 0; j < k; j++) {
      const PetscReal *d = &dx[j * nx], dth = d[n + 1];
      for (PetscInt i = 0; i < N; i++) {
        const PetscReal rx = x[2 * i], ry = x[2 * i + 1];
        dR1[j * n + 2 * i] = c * d[2 * i] - sn * d[2 * i + 1] + (-sn * rx - c * ry) * dth;
        dR1[j * n + 2 * i + 1] = sn * d[2 * i] + c * d[2 * i + 1] + (c * rx - sn * ry) * dth;
      }
    }
    if (R1)
      for (PetscInt i = 0; i < N; i++) {
        const PetscReal rx = x[2 * i], ry = x[2 * i + 1];
        R1[2 * i] = c * rx - sn * ry;
        R1[2 * i + 1] = sn * rx + c * ry;
      }
  } else {
    for (PetscInt j = 0; j < k; j++)
      for (PetscInt c = 0; c < n; c++) dR1[j * n + c] = dx[j * nx + c];
    if (R1)
      for (PetscInt c = 0; c < n; c++) R1[c] = x[c];
  }
}

/* The replay of the step sizes h[0..n-1] from (t0, R0), as IntegratorIntegrateSteps() takes it, with the tangents
   dR0 (n_fil x k, column-major: k directions in lab positions) carried to dR1. R1 may be NULL. Rodas5P only. */
PetscErrorCode IntegratorTangentSteps(Integrator in, PetscReal t0, PetscReal t1, PetscInt nsteps, const PetscReal h[],
                                      const PetscReal R0[], PetscInt k, const PetscReal dR0[], PetscReal R1[],
                                      PetscReal dR1[])
{
  Tangent         t;
  Filament        fil;
  PetscInt        n;
  IntegratorFrame frame;
  PetscBool       ok, device;
  char            why[256];

  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  PetscCall(IntegratorTangentSupported(in, &ok, why, sizeof(why)));
  PetscCheck(ok, PETSC_COMM_SELF, PETSC_ERR_SUP, "the tangent of the map: %s", why);
  PetscCheck(nsteps > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "IntegratorTangentSteps(): no steps to replay");
  (void)t1;
  PetscCall(IntegratorGetFilament(in, &fil));
  PetscCall(FilamentGetStateSize(fil, &n));
  PetscCall(IntegratorGetFrame(in, &frame));
  PetscCall(TangentCreate(in, k, &t));
  StateFromPositions(n, t.nx, t0, R0, k, dR0, t.x, t.dx);
  PetscCall(IntegratorTangentOnDevice(in, &device));
  if (device)
    PetscCall(FilamentCUDATangentSteps(fil, t.s, t.gamma, t.a, t.C, t.m, nsteps, h, TANGENT_K_STEP, t.x, k, t.dx));
  else
    for (PetscInt q = 0; q < nsteps; q++) PetscCall(TangentStep(in, &t, h[q]));
  PositionsFromState(frame, n, t.nx, t.x, k, t.dx, R1, dR1);
  PetscCall(TangentDestroy(&t));
  PetscFunctionReturn(0);
}

/* The stored linearization of a record, for products along a few directions at a time (a GMRES or Krylov-Schur
   product). The path above builds three dense Jacobians a stage, which pays only when they serve many directions.
   Here what does not depend on the direction is kept per step: the start X0, the stage increments u_i, the stage
   values f(Y_i) and the LU factors of W (within the memory budget; beyond it W is rebuilt and factored at every
   product, one Jacobian and one LU a step). They are captured from the map itself as it runs (the CPU step's own
   factors, src/integrator.c HostLU; IntegratorCaptureLinearization), or else made by one replay of the steps
   (IntegratorLinearizationSetUp). A product then costs, per step and for all k directions at once:
     J(Y_i) dY_i     analytic (IntegratorStateJacobianApplyAt: one pass over the bead pairs a stage),
     K_i dX0         a difference of analytic products along the eight u_i,
                       forward:  K_i d = (J(X0 + t d) u_i - J(X0) u_i) / t + O(t), J(X0) u_i kept per record,
                       central:  (J(X0 + t d) u_i - J(X0 - t d) u_i) / (2 t) + O(t^2),
                     one pass for all eight u_i a side,
   and one solve per stage with the stored factors: no Jacobian, no factorization. The only approximation is the
   difference in K_i; its step t = 5e-4 (forward) or 3e-3 (central, as the exact path's) bond lengths over the
   direction's largest entry balances truncation against rounding, which grows with J's stiffness as eps |J u| / t:
   1e-10 to 5e-7 relative to the exact path at N <= 48 (tests/test_tangent.c). In bond lengths, because J varies on
   that scale: in filament lengths the central step was a quarter bond at N = 256, and the central and forward
   products differed by 6e-5 there; in bond lengths by 5e-7 (bench_tangent_cost -N 256 -k 2). */
#define TANGENT_K_STEP_FORWARD 5e-4
#define TANGENT_CHUNK          32 /* steps of factors per allocation: a record grows without copying its factors */

struct _n_IntegratorLinearization {
  Integrator      in;
  IntegratorFrame frame;
  PetscInt        n, nx, s, nsteps, ncap, kcap;
  PetscReal       gamma, a[TANGENT_MAX_STAGES * TANGENT_MAX_STAGES], C[TANGENT_MAX_STAGES * TANGENT_MAX_STAGES];
  PetscReal       m[TANGENT_MAX_STAGES], bond;
  PetscReal      *h, *x0, *u, *fy, *ju; /* per step: h, X0, u_i, f(Y_i), J(X0) u_i (s nx each but h, x0) */
  PetscReal      *x1;                   /* the end state */
  PetscBool       have_ju;              /* ju computed for this record */
  PetscBool       complete;             /* a whole record is held (set up, or captured to its end) */
  PetscBool       stored;               /* the factors of every step are kept (else W is rebuilt per product) */
  size_t          max_bytes;            /* the factors' budget of the record being captured */
  PetscInt        nchunk, chunkcap;     /* chunks of TANGENT_CHUNK steps' factors allocated, and room for pointers */
  PetscReal     **Wc;                   /* factors, chunk by chunk */
  PetscBLASInt  **pc;                   /* their pivots */
  PetscReal      *W1;                   /* one step's factors when they are not stored */
  PetscBLASInt   *piv1;
  PetscReal      *y, *w;                       /* work: nx each */
  PetscReal      *jp, *jm;                     /* work: s nx each */
  PetscReal      *dx, *dy, *du, *kd, *jd;      /* work: nx k, nx k, s nx k, s nx k (K_i d_j), nx k */
};

PetscErrorCode IntegratorLinearizationCreate(Integrator in, IntegratorLinearization *lin)
{
  IntegratorLinearization L;
  Filament                fil;
  PetscReal               a, d;
  PetscInt                N, dim;

  PetscFunctionBeginUser;
  PetscCall(IntegratorSetUp(in));
  PetscCall(PetscCalloc1(1, &L));
  L->in = in;
  PetscCall(IntegratorGetStateSize(in, &L->nx));
  PetscCall(IntegratorGetFrame(in, &L->frame));
  PetscCall(IntegratorGetFilament(in, &fil));
  PetscCall(FilamentGetStateSize(fil, &L->n));
  PetscCall(FilamentGetGeometry(fil, &a, &d));
  PetscCall(FilamentGetBeads(fil, &N, &dim));
  L->bond = a;
  PetscCall(IntegratorRodas5PTableau(&L->s, &L->gamma, L->a, L->C, L->m));
  PetscCall(PetscMalloc4(L->nx, &L->y, L->nx, &L->w, L->s * L->nx, &L->jp, L->s * L->nx, &L->jm));
  PetscCall(PetscMalloc3(L->nx, &L->x1, L->nx * L->nx, &L->W1, L->nx, &L->piv1));
  *lin = L;
  PetscFunctionReturn(0);
}

static PetscErrorCode LinearizationFreeFactors(IntegratorLinearization L)
{
  PetscFunctionBeginUser;
  for (PetscInt c = 0; c < L->nchunk; c++) PetscCall(PetscFree2(L->Wc[c], L->pc[c]));
  PetscCall(PetscFree2(L->Wc, L->pc));
  L->nchunk = L->chunkcap = 0;
  L->stored = PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorLinearizationDestroy(IntegratorLinearization *lin)
{
  IntegratorLinearization L = *lin;

  PetscFunctionBeginUser;
  if (!L) PetscFunctionReturn(0);
  PetscCall(LinearizationFreeFactors(L));
  PetscCall(PetscFree5(L->h, L->x0, L->u, L->fy, L->ju));
  PetscCall(PetscFree3(L->x1, L->W1, L->piv1));
  PetscCall(PetscFree4(L->y, L->w, L->jp, L->jm));
  PetscCall(PetscFree5(L->dx, L->dy, L->du, L->kd, L->jd));
  PetscCall(PetscFree(L));
  *lin = NULL;
  PetscFunctionReturn(0);
}

static double FactorBytes(IntegratorLinearization L, PetscInt nsteps)
{
  return (double)nsteps * L->nx * (L->nx * sizeof(PetscReal) + sizeof(PetscBLASInt));
}

/* Room for step q's data (and, while they are stored, its factors); beyond the budget the factors are dropped */
static PetscErrorCode LinearizationReserve(IntegratorLinearization L, PetscInt q)
{
  const PetscInt nx = L->nx, s = L->s;

  PetscFunctionBeginUser;
  if (q >= L->ncap) { /* kept across records: a record of as many steps touches no new pages */
    const PetscInt cap = PetscMax(q + 1, (PetscInt)(1.25 * L->ncap) + 16);
    PetscReal     *h, *x0, *u, *fy, *ju;
    PetscCall(PetscMalloc5(cap, &h, cap * nx, &x0, cap * s * nx, &u, cap * s * nx, &fy, cap * s * nx, &ju));
    if (L->ncap) {
      PetscCall(PetscArraycpy(h, L->h, q));
      PetscCall(PetscArraycpy(x0, L->x0, q * nx));
      PetscCall(PetscArraycpy(u, L->u, q * s * nx));
      PetscCall(PetscArraycpy(fy, L->fy, q * s * nx));
    }
    PetscCall(PetscFree5(L->h, L->x0, L->u, L->fy, L->ju));
    L->h = h, L->x0 = x0, L->u = u, L->fy = fy, L->ju = ju, L->ncap = cap;
  }
  if (!L->stored) PetscFunctionReturn(0);
  if (FactorBytes(L, q + 1) > (double)L->max_bytes) {
    PetscCall(LinearizationFreeFactors(L));
    PetscFunctionReturn(0);
  }
  if (q / TANGENT_CHUNK >= L->nchunk) {
    if (L->nchunk == L->chunkcap) {
      PetscReal    **Wc;
      PetscBLASInt **pc;
      const PetscInt cap = 2 * L->chunkcap + 8;
      PetscCall(PetscCalloc2(cap, &Wc, cap, &pc));
      for (PetscInt c = 0; c < L->nchunk; c++) Wc[c] = L->Wc[c], pc[c] = L->pc[c];
      PetscCall(PetscFree2(L->Wc, L->pc));
      L->Wc = Wc, L->pc = pc, L->chunkcap = cap;
    }
    PetscCall(PetscMalloc2(TANGENT_CHUNK * nx * nx, &L->Wc[L->nchunk], TANGENT_CHUNK * nx, &L->pc[L->nchunk]));
    L->nchunk++;
  }
  PetscFunctionReturn(0);
}

/* Step q's factors: stored, or (not stored) the one-step buffer */
static void StepFactors(IntegratorLinearization L, PetscInt q, PetscReal **W, PetscBLASInt **piv)
{
  if (L->stored) {
    *W   = &L->Wc[q / TANGENT_CHUNK][(q % TANGENT_CHUNK) * L->nx * L->nx];
    *piv = &L->pc[q / TANGENT_CHUNK][(q % TANGENT_CHUNK) * L->nx];
  } else *W = L->W1, *piv = L->piv1;
}

/* A new record: nothing held, the factors stored while they fit in max_bytes */
static PetscErrorCode LinearizationBegin(IntegratorLinearization L, size_t max_bytes)
{
  PetscFunctionBeginUser;
  L->nsteps    = 0;
  L->complete  = PETSC_FALSE;
  L->have_ju   = PETSC_FALSE;
  L->max_bytes = max_bytes;
  L->stored    = (PetscBool)(max_bytes > 0);
  PetscFunctionReturn(0);
}

/* W = I/(h gamma) - J(x), LU-factored into W, piv */
static PetscErrorCode LinearizationFactor(IntegratorLinearization L, const PetscReal x[], PetscReal h, PetscReal W[],
                                          PetscBLASInt piv[])
{
  const PetscInt  nx = L->nx;
  const PetscReal shift = 1 / (h * L->gamma);
  PetscBLASInt    bn, info;

  PetscFunctionBeginUser;
  PetscCall(PetscBLASIntCast(nx, &bn));
  PetscCall(IntegratorStateJacobian(L->in, x, W));
  for (PetscInt c = 0; c < nx * nx; c++) W[c] = -W[c];
  for (PetscInt c = 0; c < nx; c++) W[c * nx + c] += shift;
  PetscCallBLAS("LAPACKgetrf", LAPACKgetrf_(&bn, &bn, W, &bn, piv, &info));
  PetscCheck(!info, PETSC_COMM_SELF, PETSC_ERR_MAT_LU_ZRPVT,
             "the tangent's step matrix is singular (LAPACK getrf info %d)", (int)info);
  PetscFunctionReturn(0);
}

static PetscReal MaxAbs(PetscInt n, const PetscReal x[])
{
  PetscReal r = 0;
  for (PetscInt c = 0; c < n; c++) r = PetscMax(r, PetscAbsReal(x[c]));
  return r;
}

/* Replays the step sizes h[0..nsteps-1] from (t0, R0) as IntegratorTangentSteps() does and keeps what the products
   need; R1 (may be NULL) gets the end positions. The factors are kept if they take at most max_bytes. */
PetscErrorCode IntegratorLinearizationSetUp(IntegratorLinearization L, PetscReal t0, PetscInt nsteps,
                                            const PetscReal h[], const PetscReal R0[], size_t max_bytes, PetscReal R1[])
{
  const PetscInt nx = L->nx, s = L->s;
  PetscBLASInt   bn, bone = 1, info;
  PetscBool      ok;
  char           why[256];

  PetscFunctionBeginUser;
  PetscCall(IntegratorTangentSupported(L->in, &ok, why, sizeof(why)));
  PetscCheck(ok, PETSC_COMM_SELF, PETSC_ERR_SUP, "the tangent of the map: %s", why);
  PetscCheck(nsteps > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "IntegratorLinearizationSetUp(): no steps to replay");
  PetscCall(PetscBLASIntCast(nx, &bn));
  PetscCall(LinearizationBegin(L, FactorBytes(L, nsteps) <= (double)max_bytes ? max_bytes : 0));
  if (!L->stored) PetscCall(LinearizationFreeFactors(L));
  StateFromPositions(L->n, nx, t0, R0, 0, NULL, L->x1, NULL);
  for (PetscInt q = 0; q < nsteps; q++) {
    PetscReal    *x0, *u, *fy, *W;
    PetscBLASInt *piv;

    PetscCall(LinearizationReserve(L, q));
    x0 = &L->x0[q * nx], u = &L->u[q * s * nx], fy = &L->fy[q * s * nx];
    StepFactors(L, q, &W, &piv);
    L->h[q] = h[q];
    PetscCall(PetscArraycpy(x0, L->x1, nx));
    PetscCall(LinearizationFactor(L, x0, h[q], W, piv));
    for (PetscInt i = 0; i < s; i++) {
      PetscReal *ui = &u[i * nx];
      PetscCall(PetscArraycpy(L->y, x0, nx));
      for (PetscInt j = 0; j < i; j++)
        if (L->a[i * s + j] != 0)
          for (PetscInt c = 0; c < nx; c++) L->y[c] += L->a[i * s + j] * u[j * nx + c];
      PetscCall(IntegratorStateFunction(L->in, L->y, &fy[i * nx]));
      PetscCall(PetscArraycpy(ui, &fy[i * nx], nx));
      for (PetscInt j = 0; j < i; j++)
        for (PetscInt c = 0; c < nx; c++) ui[c] += L->C[i * s + j] / h[q] * u[j * nx + c];
      PetscCallBLAS("LAPACKgetrs", LAPACKgetrs_("N", &bn, &bone, W, &bn, piv, ui, &bn, &info));
    }
    for (PetscInt i = 0; i < s; i++)
      for (PetscInt c = 0; c < nx; c++) L->x1[c] += L->m[i] * u[i * nx + c];
    L->nsteps = q + 1;
  }
  L->complete = PETSC_TRUE;
  if (R1) PositionsFromState(L->frame, L->n, nx, L->x1, 0, NULL, R1, NULL);
  PetscFunctionReturn(0);
}

/* Capture from a running map (src/integrator.c, RecordStep): a record begins, takes each accepted step as the
   Rodas5P step left it (X0, u_i, -f(Y_i), and the factors of W that its solves used), and ends at the end state. */
PetscErrorCode IntegratorLinearizationCaptureBegin(IntegratorLinearization L, size_t max_bytes)
{
  PetscFunctionBeginUser;
  PetscCall(LinearizationBegin(L, max_bytes));
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorLinearizationCaptureStep(IntegratorLinearization L, PetscReal h, const PetscReal x0[],
                                                  const PetscReal *const u[], const PetscReal *const mf[],
                                                  const PetscReal W[], const PetscBLASInt piv[])
{
  const PetscInt nx = L->nx, s = L->s, q = L->nsteps;
  PetscReal     *Wq;
  PetscBLASInt  *pq;

  PetscFunctionBeginUser;
  PetscCall(LinearizationReserve(L, q));
  L->h[q] = h;
  PetscCall(PetscArraycpy(&L->x0[q * nx], x0, nx));
  for (PetscInt i = 0; i < s; i++) {
    PetscReal *fy = &L->fy[(q * s + i) * nx];
    PetscCall(PetscArraycpy(&L->u[(q * s + i) * nx], u[i], nx));
    for (PetscInt c = 0; c < nx; c++) fy[c] = -mf[i][c];
  }
  if (L->stored) {
    StepFactors(L, q, &Wq, &pq);
    PetscCall(PetscArraycpy(Wq, W, nx * nx));
    PetscCall(PetscArraycpy(pq, piv, nx));
  }
  L->nsteps = q + 1;
  PetscFunctionReturn(0);
}

PetscErrorCode IntegratorLinearizationCaptureEnd(IntegratorLinearization L, const PetscReal x1[])
{
  PetscFunctionBeginUser;
  PetscCall(PetscArraycpy(L->x1, x1, L->nx));
  L->complete = (PetscBool)(L->nsteps > 0);
  PetscFunctionReturn(0);
}

/* Whether the linearization holds a whole record (captured or set up), and the end positions of it */
PetscErrorCode IntegratorLinearizationGetComplete(IntegratorLinearization L, PetscBool *complete, PetscReal R1[])
{
  PetscFunctionBeginUser;
  *complete = L->complete;
  if (L->complete && R1) PositionsFromState(L->frame, L->n, L->nx, L->x1, 0, NULL, R1, NULL);
  PetscFunctionReturn(0);
}

/* dR1 = (d R1 / d R0) dR0 for k directions (n x k, column-major, lab positions) */
PetscErrorCode IntegratorLinearizationApply(IntegratorLinearization L, IntegratorDifference dif, PetscInt k,
                                            const PetscReal dR0[], PetscReal dR1[])
{
  const PetscInt  nx = L->nx, s = L->s;
  const PetscBool central = (PetscBool)(dif == INTEGRATOR_DIFFERENCE_CENTRAL);
  PetscBLASInt    bn, bk, info;

  PetscFunctionBeginUser;
  PetscCheck(L->complete, PETSC_COMM_SELF, PETSC_ERR_ORDER,
             "IntegratorLinearizationApply() before a record was set up or captured");
  if (!central && !L->have_ju) { /* J(X0) u_i of every step, for the forward differences; f(X0) = f(Y_1) */
    for (PetscInt q = 0; q < L->nsteps; q++)
      PetscCall(IntegratorStateJacobianApplyAt(L->in, &L->x0[q * nx], &L->fy[q * s * nx], s, &L->u[q * s * nx],
                                               &L->ju[q * s * nx]));
    L->have_ju = PETSC_TRUE;
  }
  PetscCall(PetscBLASIntCast(nx, &bn));
  PetscCall(PetscBLASIntCast(k, &bk));
  if (k > L->kcap) {
    PetscCall(PetscFree5(L->dx, L->dy, L->du, L->kd, L->jd));
    PetscCall(PetscMalloc5(nx * k, &L->dx, nx * k, &L->dy, s * nx * k, &L->du, s * nx * k, &L->kd, nx * k, &L->jd));
    L->kcap = k;
  }
  StateFromPositions(L->n, nx, 0, dR0, k, dR0, L->w, L->dx); /* only the tangents matter here */
  for (PetscInt q = 0; q < L->nsteps; q++) {
    const PetscReal *x0 = &L->x0[q * nx], *u = &L->u[q * s * nx], *fy = &L->fy[q * s * nx], hq = L->h[q];
    PetscReal       *W;
    PetscBLASInt    *piv;

    StepFactors(L, q, &W, &piv);
    if (!L->stored) PetscCall(LinearizationFactor(L, x0, hq, W, piv));
    for (PetscInt j = 0; j < k; j++) { /* K_i d_j for every stage i: kd[(i k + j) nx] */
      const PetscReal *dxj = &L->dx[j * nx], dmax = MaxAbs(nx, dxj);
      const PetscReal  t = dmax > 0 ? (central ? TANGENT_K_STEP : TANGENT_K_STEP_FORWARD) * L->bond / dmax : 0;
      if (t == 0) {
        for (PetscInt i = 0; i < s; i++) PetscCall(PetscArrayzero(&L->kd[(i * k + j) * nx], nx));
        continue;
      }
      for (PetscInt c = 0; c < nx; c++) L->y[c] = x0[c] + t * dxj[c];
      PetscCall(IntegratorStateJacobianApplyAt(L->in, L->y, NULL, s, u, L->jp));
      if (central) {
        for (PetscInt c = 0; c < nx; c++) L->y[c] = x0[c] - t * dxj[c];
        PetscCall(IntegratorStateJacobianApplyAt(L->in, L->y, NULL, s, u, L->jm));
      }
      for (PetscInt i = 0; i < s; i++) {
        const PetscReal *p = &L->jp[i * nx], *mm = central ? &L->jm[i * nx] : &L->ju[(q * s + i) * nx];
        PetscReal       *kd = &L->kd[(i * k + j) * nx];
        const PetscReal  den = central ? 2 * t : t;
        for (PetscInt c = 0; c < nx; c++) kd[c] = (p[c] - mm[c]) / den;
      }
    }
    for (PetscInt i = 0; i < s; i++) {
      PetscReal *dui = &L->du[i * nx * k];

      PetscCall(PetscArraycpy(L->y, x0, nx)); /* the stage argument Y_i and its tangents dY_i */
      for (PetscInt j = 0; j < i; j++)
        if (L->a[i * s + j] != 0)
          for (PetscInt c = 0; c < nx; c++) L->y[c] += L->a[i * s + j] * u[j * nx + c];
      PetscCall(PetscArraycpy(L->dy, L->dx, nx * k));
      for (PetscInt j = 0; j < i; j++)
        if (L->a[i * s + j] != 0)
          for (PetscInt c = 0; c < nx * k; c++) L->dy[c] += L->a[i * s + j] * L->du[j * nx * k + c];
      PetscCall(IntegratorStateJacobianApplyAt(L->in, L->y, &fy[i * nx], k, L->dy, L->jd));
      for (PetscInt c = 0; c < nx * k; c++) dui[c] = L->jd[c] + L->kd[i * k * nx + c];
      for (PetscInt j = 0; j < i; j++)
        for (PetscInt c = 0; c < nx * k; c++) dui[c] += L->C[i * s + j] / hq * L->du[j * nx * k + c];
      PetscCallBLAS("LAPACKgetrs", LAPACKgetrs_("N", &bn, &bk, W, &bn, piv, dui, &bn, &info));
    }
    for (PetscInt i = 0; i < s; i++)
      for (PetscInt c = 0; c < nx * k; c++) L->dx[c] += L->m[i] * L->du[i * nx * k + c];
  }
  PositionsFromState(L->frame, L->n, nx, L->x1, k, L->dx, NULL, dR1);
  PetscFunctionReturn(0);
}

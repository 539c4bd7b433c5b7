/* Unit tests of the filament model: forces = -grad H (finite differences), force- and torque-free, the analytic
   force and velocity Jacobians against central differences, RPY symmetric positive definite (random and
   compressed chains), Oseen far field, continuity at R = d, and the exact curvature round trip. */
#include <private/filamentimpl.h>
#include <petscblaslapack.h>

#include "check.h"

/* Random bent chain with bond lengths a (1 +- 0.2): a reproducible generator so the test needs no rand(). */
static PetscErrorCode RandomChain(Filament f, PetscRandom rnd, PetscReal spread, PetscReal R[])
{
  PetscReal phi = 0.3, theta = 1.2;

  PetscFunctionBeginUser;
  for (PetscInt c = 0; c < f->dim; c++) R[c] = 0;
  for (PetscInt i = 1; i < f->N; i++) {
    PetscReal u1, u2, u3, l;
    PetscCall(PetscRandomGetValueReal(rnd, &u1));
    PetscCall(PetscRandomGetValueReal(rnd, &u2));
    PetscCall(PetscRandomGetValueReal(rnd, &u3));
    phi += spread * (u1 - 0.5);
    theta += f->dim == 3 ? spread * (u3 - 0.5) : 0;
    l = f->a * (1 + 0.4 * (u2 - 0.5));
    if (f->dim == 2) {
      R[i * 2 + 0] = R[(i - 1) * 2 + 0] + l * PetscCosReal(phi);
      R[i * 2 + 1] = R[(i - 1) * 2 + 1] + l * PetscSinReal(phi);
    } else {
      R[i * 3 + 0] = R[(i - 1) * 3 + 0] + l * PetscCosReal(phi) * PetscSinReal(theta);
      R[i * 3 + 1] = R[(i - 1) * 3 + 1] + l * PetscSinReal(phi) * PetscSinReal(theta);
      R[i * 3 + 2] = R[(i - 1) * 3 + 2] + l * PetscCosReal(theta);
    }
  }
  PetscFunctionReturn(0);
}

static PetscErrorCode MakeFilament(PetscInt N, PetscInt dim, PetscReal mu, FilamentHydro hydro, Filament *f)
{
  PetscFunctionBeginUser;
  PetscCall(FilamentCreate(PETSC_COMM_SELF, f));
  PetscCall(FilamentSetBeads(*f, N, dim));
  PetscCall(FilamentSetParameters(*f, mu, 0.75, 16, 1));
  PetscCall(FilamentSetHydro(*f, hydro));
  PetscCall(FilamentSetUp(*f));
  PetscFunctionReturn(0);
}

static PetscReal MaxAbs(PetscInt n, const PetscReal *x)
{
  PetscReal m = 0;
  for (PetscInt i = 0; i < n; i++) m = PetscMax(m, PetscAbsReal(x[i]));
  return m;
}

/* Forces against central differences of the energy; sum F = 0 and sum R x F = 0. */
static PetscErrorCode TestForces(PetscRandom rnd, PetscInt dim)
{
  Filament  f;
  PetscInt  n;
  PetscReal *R, *F, err = 0, h, fmax, tq[3] = {0, 0, 0}, sf[3] = {0, 0, 0};

  PetscFunctionBeginUser;
  PetscCall(MakeFilament(20, dim, 1e5, FILAMENT_HYDRO_RPY, &f));
  n = f->N * dim;
  PetscCall(PetscMalloc2(n, &R, n, &F));
  PetscCall(RandomChain(f, rnd, 1.0, R));
  PetscCall(FilamentForces(f, R, F));
  fmax = MaxAbs(n, F);
  h    = 1e-6 * f->a;
  for (PetscInt k = 0; k < n; k++) {
    PetscReal ebp, esp, ebm, esm, r0 = R[k];
    R[k] = r0 + h;
    PetscCall(FilamentEnergy(f, R, &ebp, &esp));
    R[k] = r0 - h;
    PetscCall(FilamentEnergy(f, R, &ebm, &esm));
    R[k] = r0;
    err  = PetscMax(err, PetscAbsReal(-(ebp + esp - ebm - esm) / (2 * h) - F[k]));
  }
  CHECK(err <= 1e-6 * fmax, "dim %d: forces differ from -grad H by %g (max force %g)\n", (int)dim, (double)err,
        (double)fmax);
  for (PetscInt i = 0; i < f->N; i++) {
    const PetscReal *r = &R[i * dim], *g = &F[i * dim];
    for (PetscInt c = 0; c < dim; c++) sf[c] += g[c];
    if (dim == 2) tq[2] += r[0] * g[1] - r[1] * g[0];
    else {
      tq[0] += r[1] * g[2] - r[2] * g[1];
      tq[1] += r[2] * g[0] - r[0] * g[2];
      tq[2] += r[0] * g[1] - r[1] * g[0];
    }
  }
  CHECK(MaxAbs(3, sf) <= 1e-12 * fmax * f->N, "dim %d: net force %g\n", (int)dim, (double)MaxAbs(3, sf));
  CHECK(MaxAbs(3, tq) <= 1e-12 * fmax * f->N, "dim %d: net torque %g\n", (int)dim, (double)MaxAbs(3, tq));
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "forces dim %d: |F + grad H| / max|F| = %.2e, net force %.1e, net torque %.1e\n", (int)dim,
                        (double)(err / fmax), (double)MaxAbs(3, sf), (double)MaxAbs(3, tq)));
  PetscCall(PetscFree2(R, F));
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

/* Analytic Jacobians (dF/dR and dV/dR) against central differences, on a bent and compressed chain. */
static PetscErrorCode TestJacobians(PetscRandom rnd, PetscInt dim, FilamentHydro hydro)
{
  Filament  f;
  PetscInt  n;
  PetscReal *R, *J, *dF, *Vp, *Vm, *Fp, *Fm, errV = 0, errF = 0, scaleV = 0, scaleF = 0, h;

  PetscFunctionBeginUser;
  PetscCall(MakeFilament(12, dim, 1e5, hydro, &f));
  n = f->N * dim;
  PetscCall(PetscMalloc4(n, &R, n * n, &J, n * n, &dF, n, &Vp));
  PetscCall(PetscMalloc3(n, &Vm, n, &Fp, n, &Fm));
  PetscCall(RandomChain(f, rnd, 2.5, R)); /* strongly bent: some non-neighbours overlap (R < d) */
  PetscCall(FilamentVelocityJacobian(f, 0.7, R, n, J)); /* column-major */
  PetscCall(FilamentForceJacobian(f, R, dF));
  h = 1e-6 * f->a;
  for (PetscInt k = 0; k < n; k++) {
    PetscReal r0 = R[k];
    R[k] = r0 + h;
    PetscCall(FilamentVelocity(f, 0.7, R, Vp));
    PetscCall(FilamentForces(f, R, Fp));
    R[k] = r0 - h;
    PetscCall(FilamentVelocity(f, 0.7, R, Vm));
    PetscCall(FilamentForces(f, R, Fm));
    R[k] = r0;
    for (PetscInt i = 0; i < n; i++) {
      errV   = PetscMax(errV, PetscAbsReal((Vp[i] - Vm[i]) / (2 * h) - J[k * n + i]));
      errF   = PetscMax(errF, PetscAbsReal((Fp[i] - Fm[i]) / (2 * h) - dF[i * n + k]));
      scaleV = PetscMax(scaleV, PetscAbsReal(J[k * n + i]));
      scaleF = PetscMax(scaleF, PetscAbsReal(dF[i * n + k]));
    }
  }
  CHECK(errV <= 1e-6 * scaleV, "dim %d hydro %s: velocity Jacobian error %g (scale %g)\n", (int)dim,
        FilamentHydros[hydro], (double)errV, (double)scaleV);
  CHECK(errF <= 1e-6 * scaleF, "dim %d hydro %s: force Jacobian error %g (scale %g)\n", (int)dim, FilamentHydros[hydro],
        (double)errF, (double)scaleF);
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "jacobians dim %d %s: dV/dR rel err %.2e, dF/dR rel err %.2e\n", (int)dim,
                        FilamentHydros[hydro], (double)(errV / scaleV), (double)(errF / scaleF)));
  PetscCall(PetscFree4(R, J, dF, Vp));
  PetscCall(PetscFree3(Vm, Fp, Fm));
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

/* Smallest eigenvalue of the symmetric matrix M (n x n) via LAPACK syev; also returns the asymmetry. */
static PetscErrorCode SymmetricCheck(PetscInt n, PetscReal *M, PetscReal *asym, PetscReal *lmin)
{
  PetscBLASInt bn, lwork, info;
  PetscReal   *A, *w, *work;

  PetscFunctionBeginUser;
  *asym = 0;
  for (PetscInt i = 0; i < n; i++)
    for (PetscInt j = 0; j < n; j++) *asym = PetscMax(*asym, PetscAbsReal(M[i * n + j] - M[j * n + i]));
  PetscCall(PetscBLASIntCast(n, &bn));
  lwork = 4 * bn;
  PetscCall(PetscMalloc3(n * n, &A, n, &w, 4 * n, &work));
  PetscCall(PetscArraycpy(A, M, n * n));
  PetscCallBLAS("LAPACKsyev", LAPACKsyev_("N", "U", &bn, A, &bn, w, work, &lwork, &info));
  PetscCheck(!info, PETSC_COMM_SELF, PETSC_ERR_LIB, "syev failed %d", (int)info);
  *lmin = w[0];
  PetscCall(PetscFree3(A, w, work));
  PetscFunctionReturn(0);
}

static PetscErrorCode TestMobility(PetscRandom rnd, PetscInt dim)
{
  Filament  f;
  PetscInt  n;
  PetscReal *R, *M, *F, *U, *U2, asym, lmin, err;

  PetscFunctionBeginUser;
  PetscCall(MakeFilament(40, dim, 1e5, FILAMENT_HYDRO_RPY, &f));
  n = f->N * dim;
  PetscCall(PetscMalloc5(n, &R, n * n, &M, n, &F, n, &U, n, &U2));
  /* random bent chain, then a compressed one (spacing 0.3 d .. 1 d) folded onto itself */
  for (PetscInt pass = 0; pass < 2; pass++) {
    if (!pass) PetscCall(RandomChain(f, rnd, 1.5, R));
    else {
      for (PetscInt i = 0; i < f->N; i++) {
        PetscReal u;
        PetscCall(PetscRandomGetValueReal(rnd, &u));
        for (PetscInt c = 0; c < dim; c++) R[i * dim + c] = 0;
        R[i * dim + 0] = (i % 10) * f->d * (0.3 + 0.7 * u);
        R[i * dim + 1] = (i / 10) * 0.5 * f->d;
      }
    }
    PetscCall(FilamentMobilityMatrix(f, R, M));
    PetscCall(SymmetricCheck(n, M, &asym, &lmin));
    CHECK(asym <= 1e-14 * f->mu0, "%s chain: RPY asymmetry %g\n", pass ? "compressed" : "random", (double)asym);
    CHECK(lmin > 0, "%s chain: RPY not positive definite, lambda_min %g\n", pass ? "compressed" : "random",
          (double)lmin);
    /* the pairwise product equals the dense matrix times F */
    for (PetscInt k = 0; k < n; k++) PetscCall(PetscRandomGetValueReal(rnd, &F[k]));
    PetscCall(FilamentMobilityApply(f, R, F, U));
    for (PetscInt i = 0; i < n; i++) {
      U2[i] = 0;
      for (PetscInt k = 0; k < n; k++) U2[i] += M[i * n + k] * F[k];
    }
    for (PetscInt i = 0; i < n; i++) U2[i] -= U[i];
    err = MaxAbs(n, U2) / MaxAbs(n, U);
    CHECK(err <= 1e-13, "%s chain: M F differs from the dense product by %g\n", pass ? "compressed" : "random",
          (double)err);
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "mobility dim %d %s: asymmetry %.1e, lambda_min/mu0 %.3e, apply vs dense %.1e\n", (int)dim,
                          pass ? "compressed" : "random", (double)asym, (double)(lmin / f->mu0), (double)err));
  }
  PetscCall(PetscFree5(R, M, F, U, U2));
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

/* Two beads: continuity at R = d, and the Oseen limit 8 pi eta R M -> I + RR/R^2 with O((d/R)^2) error. */
static PetscErrorCode TestPairLimits(void)
{
  Filament  f;
  PetscReal R[4], M[16], Mlo[16], Mhi[16], prev = 0, jump = 0;

  PetscFunctionBeginUser;
  PetscCall(MakeFilament(2 + 1, 2, 1e5, FILAMENT_HYDRO_RPY, &f));
  /* use beads 0 and 2 of a 3-bead filament through a 2-bead sub-problem: set N = 2 directly */
  f->N = 2;
  for (PetscInt side = 0; side < 2; side++) {
    const PetscReal r = f->d * (side ? 1 + 1e-12 : 1 - 1e-12);
    R[0] = R[1] = 0;
    R[2]        = r * 0.6;
    R[3]        = r * 0.8;
    PetscCall(FilamentMobilityMatrix(f, R, side ? Mhi : Mlo));
  }
  for (PetscInt k = 0; k < 16; k++) jump = PetscMax(jump, PetscAbsReal(Mhi[k] - Mlo[k]));
  CHECK(jump <= 1e-9 * f->mu0, "RPY jumps by %g at R = d\n", (double)jump);
  for (PetscInt e = 1; e <= 3; e++) {
    const PetscReal r = f->d * PetscPowReal(10.0, e), ex = 0.6, ey = 0.8;
    PetscReal       err = 0, oseen[4] = {1 + ex * ex, ex * ey, ex * ey, 1 + ey * ey};
    R[0] = R[1] = 0;
    R[2]        = r * ex;
    R[3]        = r * ey;
    PetscCall(FilamentMobilityMatrix(f, R, M));
    for (PetscInt a = 0; a < 2; a++)
      for (PetscInt b = 0; b < 2; b++) err = PetscMax(err, PetscAbsReal(r * M[a * 4 + 2 + b] - oseen[a * 2 + b]));
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "oseen R = %g d: |8 pi eta R M - (I + RR/R^2)| = %.3e\n", (double)(r / f->d),
                          (double)err));
    if (e > 1)
      CHECK(PetscAbsReal(prev / err - 100) < 5, "Oseen error does not fall as (d/R)^2: ratio %g\n",
            (double)(prev / err));
    prev = err;
  }
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "continuity at R = d: jump %.1e\n", (double)jump));
  f->N = 3;
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

/* kappa -> positions -> kappa is exact; positions -> kappa -> positions is exact for unit-length bonds. */
static PetscErrorCode TestCurvature(PetscRandom rnd)
{
  Filament  f;
  PetscInt  N = 64;
  PetscReal *k0, *k1, *R, *R2, err = 0, errR = 0;

  PetscFunctionBeginUser;
  PetscCall(MakeFilament(N, 2, 1e5, FILAMENT_HYDRO_RPY, &f));
  PetscCall(PetscMalloc4(N - 2, &k0, N - 2, &k1, 2 * N, &R, 2 * N, &R2));
  for (PetscInt i = 0; i < N - 2; i++) {
    PetscReal u;
    PetscCall(PetscRandomGetValueReal(rnd, &u));
    k0[i] = 40 * (u - 0.5) + 20 * PetscSinReal(0.2 * i); /* up to ~ 2/a tan(...) scale */
  }
  PetscCall(FilamentFromCurvature(f, k0, R));
  PetscCall(FilamentCurvature(f, R, k1));
  for (PetscInt i = 0; i < N - 2; i++) err = PetscMax(err, PetscAbsReal(k1[i] - k0[i]) / (1 + PetscAbsReal(k0[i])));
  PetscCall(FilamentFromCurvature(f, k1, R2));
  for (PetscInt i = 0; i < 2 * N; i++) errR = PetscMax(errR, PetscAbsReal(R2[i] - R[i]));
  CHECK(err <= 1e-12 && errR <= 1e-13, "curvature round trip errors %g (kappa) %g (positions)\n", (double)err,
        (double)errR);
  PetscCall(
      PetscPrintf(PETSC_COMM_SELF, "curvature round trip: kappa %.1e, positions %.1e\n", (double)err, (double)errR));
  PetscCall(PetscFree4(k0, k1, R, R2));
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  PetscRandom rnd;

  PetscFunctionBeginUser;
  PetscCall(PetscInitialize(&argc, &argv, NULL, NULL));
  PetscCall(PetscRandomCreate(PETSC_COMM_SELF, &rnd));
  PetscCall(PetscRandomSetSeed(rnd, 12345));
  PetscCall(PetscRandomSeed(rnd));
  for (PetscInt dim = 2; dim <= 3; dim++) {
    PetscCall(TestForces(rnd, dim));
    PetscCall(TestJacobians(rnd, dim, FILAMENT_HYDRO_RPY));
    PetscCall(TestJacobians(rnd, dim, FILAMENT_HYDRO_LOCAL));
    PetscCall(TestMobility(rnd, dim));
  }
  PetscCall(TestPairLimits());
  PetscCall(TestCurvature(rnd));
  PetscCall(PetscRandomDestroy(&rnd));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "%s: %d failures\n", failures ? "FAILED" : "OK", (int)failures));
  PetscCall(PetscFinalize());
  return failures ? 1 : 0;
}

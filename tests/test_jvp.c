/* Unit test of the analytic Jacobian products (FilamentVelocityJacobianApply, IntegratorStateJacobianApply) against
   the dense Jacobians they replace (FilamentVelocityJacobian, IntegratorStateJacobian) applied with BLAS, on random
   directions at a buckled state: planar RPY in lab and co-rotating axes, 3-D RPY, local drag, N = 5..64, and
   k = 1..11 directions (blocks of 8, 4, 2, 1 and their padding). The two are the same derivative summed in another
   order, so they agree to rounding: 1e-12 of |J| |d| (seen: ~1e-15). A second check, independent of the dense
   Jacobian: the central difference of the velocity along d agrees with the product to O(e^2) (1e-7 at e = 1e-5). */
#include <filament.h>
#include <integrator.h>
#include <private/integratorimpl.h>
#include <petscblaslapack.h>

#include "check.h"

static PetscErrorCode RunCase(const char *opts, PetscInt k)
{
  PetscOptions opt;
  Filament     fil;
  Integrator   in;
  PetscInt     nx, n;
  PetscReal   *x, *J, *D, *Y, *Z, *R, *w, *v1, *v2, T;
  PetscRandom  rnd;

  PetscFunctionBeginUser;
  PetscCall(CheckOptionsPush(NULL, opts, &opt));
  PetscCall(FilamentCreate(PETSC_COMM_SELF, &fil));
  PetscCall(FilamentSetFromOptions(fil));
  PetscCall(FilamentSetUp(fil));
  PetscCall(IntegratorCreate(fil, &in));
  PetscCall(IntegratorSetFromOptions(in));
  PetscCall(IntegratorGetStateSize(in, &nx));
  PetscCall(FilamentGetStateSize(fil, &n));
  PetscCall(PetscMalloc7(nx, &x, nx * nx, &J, nx * k, &D, nx * k, &Y, nx * k, &Z, n, &R, nx, &w));
  PetscCall(PetscMalloc2(nx, &v1, nx, &v2));
  PetscCall(FilamentInitialState(fil, R));
  PetscCall(FilamentGetPeriod(fil, &T));
  PetscCall(IntegratorIntegrate(in, 0, 0.3 * T, R, R)); /* a buckled shape at a time where the shear is on */
  PetscCall(PetscRandomCreate(PETSC_COMM_SELF, &rnd));
  PetscCall(PetscRandomSetInterval(rnd, -1, 1));
  for (PetscInt c = 0; c < nx; c++) x[c] = 0;
  PetscCall(PetscArraycpy(x, R, n));
  x[n] = 0.3 * T;
  if (nx > n + 1) x[n + 1] = 0.4; /* the frame's angle */
  for (PetscInt c = 0; c < nx * k; c++) PetscCall(PetscRandomGetValueReal(rnd, &D[c]));
  PetscCall(PetscRandomDestroy(&rnd));
  {
    PetscReal    one = 1, zero = 0, jmax = 0, dmax = 0, err = 0, fderr = 0;
    PetscBLASInt bn, bk;
    PetscCall(PetscBLASIntCast(nx, &bn));
    PetscCall(PetscBLASIntCast(k, &bk));
    PetscCall(IntegratorStateJacobian(in, x, J));
    BLASgemm_("N", "N", &bn, &bk, &bn, &one, J, &bn, D, &bn, &zero, Y, &bn);
    PetscCall(IntegratorStateJacobianApply(in, x, k, D, Z));
    for (PetscInt c = 0; c < nx * nx; c++) jmax = PetscMax(jmax, PetscAbsReal(J[c]));
    for (PetscInt c = 0; c < nx * k; c++) dmax = PetscMax(dmax, PetscAbsReal(D[c]));
    for (PetscInt c = 0; c < nx * k; c++) err = PetscMax(err, PetscAbsReal(Y[c] - Z[c]));
    err /= jmax * dmax;
    /* the last direction by a central difference of the state function, e = 1e-5 bond lengths */
    {
      const PetscReal e = 1e-5 / (n / 2), *d = &D[(k - 1) * nx];
      PetscReal       zmax = 0;
      for (PetscInt c = 0; c < nx; c++) w[c] = x[c] + e * d[c];
      PetscCall(IntegratorStateFunction(in, w, v1));
      for (PetscInt c = 0; c < nx; c++) w[c] = x[c] - e * d[c];
      PetscCall(IntegratorStateFunction(in, w, v2));
      for (PetscInt c = 0; c < nx; c++) zmax = PetscMax(zmax, PetscAbsReal(Z[(k - 1) * nx + c]));
      for (PetscInt c = 0; c < nx; c++)
        fderr = PetscMax(fderr, PetscAbsReal((v1[c] - v2[c]) / (2 * e) - Z[(k - 1) * nx + c]));
      fderr /= zmax;
    }
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "%-60s k %2d: |Jd - apply| / (|J| |d|) = %.1e, difference %.1e\n", opts,
                          (int)k, (double)err, (double)fderr));
    CHECK(err <= 1e-12, "%s k %d: analytic product differs from the dense Jacobian's by %g\n", opts, (int)k,
          (double)err);
    CHECK(fderr <= 1e-7, "%s k %d: analytic product differs from the central difference by %g\n", opts, (int)k,
          (double)fderr);
  }
  PetscCall(PetscFree7(x, J, D, Y, Z, R, w));
  PetscCall(PetscFree2(v1, v2));
  PetscCall(IntegratorDestroy(&in));
  PetscCall(FilamentDestroy(&fil));
  PetscCall(CheckOptionsPop(&opt));
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  const char    *cases[] = {"-N 16 -mu 3e5 -integ_frame lab", "-N 16 -mu 3e5 -integ_frame corotating",
                            "-N 64 -mu 8e5 -sigma 0.75 -integ_frame lab", "-N 33 -mu 5e5 -integ_frame corotating",
                            "-N 12 -mu 3e5 -dim 3 -integ_frame lab", "-N 12 -mu 3e5 -hydro local -integ_frame lab",
                            "-N 5 -mu 1e5 -d_over_a 1.5 -integ_frame lab"};
  const PetscInt ks[]    = {1, 2, 3, 8, 11};

  PetscFunctionBeginUser;
  PetscCall(PetscInitialize(&argc, &argv, NULL, NULL));
  for (size_t c = 0; c < sizeof(cases) / sizeof(cases[0]); c++)
    for (size_t q = 0; q < sizeof(ks) / sizeof(ks[0]); q++) PetscCall(RunCase(cases[c], ks[q]));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "test_jvp: %d failures\n", (int)failures));
  PetscCall(PetscFinalize());
  return failures > 0;
}

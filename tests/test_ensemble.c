/* Ensemble (src/ensemble.c): nb filaments of different mu integrated in lock step.
   (a) one member alone: the same steps as the Integrator and end states equal to 1e-13 (the same method, matrix and
       error norm; only the order of the norm's sum may differ);
   (b) members of different mu over one period: each member's error against a tight lone reference (rtol 1e-13) is at
       most 2x that of the member integrated alone at the same tolerance (plus 1e-12), although the step sequence is
       shared: the error is controlled per member, and the ensemble takes at least as many steps as its hardest member;
   (c) the emulated device path (-integ_jacobian_type cuda -integ_jacobian_emulate: the members' device steps with the
       kernels' host code and LAPACK) agrees with the host block LU to 1e-9;
   (e) the Strobe's central difference with both sides as one ensemble (-orbit_fd_batch, EnsembleIntegrateSteps on the
       Integrator's record) is bitwise the one from two frozen replays, on the CPU, for the one-period map and for a
       map of two one-period legs (StrobeSetLegs, the gauge restored between them);
   -test_device (exit 77 without a CUDA device): the ensemble all on the GPU (-mobility_type cuda: one velocity launch
       for all members, each member's step matrix and LU on the device) against the same ensemble on the CPU, one
       period at N = -test_N (64), nb = -test_nb (4) members, to 1e-7; with wall times of both and of the members
       integrated one by one on the GPU.
   (d) errors: members of different sigma are refused with a message that names the difference; a member that trips
       -integ_max_strain stops the ensemble with a message naming it and its mu. */
#include <ensemble.h>
#include <strobe.h>
#include <private/filamentimpl.h>
#include "check.h"

static PetscErrorCode MakeMembers(PetscInt nb, const PetscReal mu[], const PetscReal sigma[], PetscInt N,
                                  Filament fil[])
{
  PetscFunctionBeginUser;
  for (PetscInt b = 0; b < nb; b++) {
    PetscCall(FilamentCreate(PETSC_COMM_SELF, &fil[b]));
    PetscCall(FilamentSetBeads(fil[b], N, 2));
    PetscCall(FilamentSetFromOptions(fil[b]));
    PetscCall(FilamentSetParameters(fil[b], mu[b], sigma ? sigma[b] : 0.75, 16, 1));
    PetscCall(FilamentSetUp(fil[b]));
  }
  PetscFunctionReturn(0);
}

static PetscReal MaxDiff(PetscInt n, const PetscReal *a, const PetscReal *b)
{
  PetscReal d = 0;
  for (PetscInt i = 0; i < n; i++) d = PetscMax(d, PetscAbsReal(a[i] - b[i]));
  return d;
}

/* Member b alone with the Integrator at the current options (rtol, atol given): its end state and steps */
static PetscErrorCode Alone(Filament f, PetscReal rtol, PetscReal atol, const PetscReal R0[], PetscReal R1[],
                            PetscInt *steps)
{
  Integrator      in;
  PetscReal       T;
  IntegratorStats st;

  PetscFunctionBeginUser;
  PetscCall(IntegratorCreate(f, &in));
  PetscCall(
      IntegratorSetFrame(in, INTEGRATOR_FRAME_LAB)); /* the Ensemble integrates in lab axes: compare like with like */
  PetscCall(IntegratorSetFromOptions(in));
  PetscCall(IntegratorSetTolerances(in, rtol, atol));
  PetscCall(FilamentGetPeriod(f, &T));
  PetscCall(IntegratorIntegrate(in, 0, T, R0, R1));
  PetscCall(IntegratorGetStats(in, &st));
  if (steps) *steps = st.steps;
  PetscCall(IntegratorDestroy(&in));
  PetscFunctionReturn(0);
}

static PetscErrorCode Together(PetscInt nb, Filament fil[], PetscReal rtol, const PetscReal R0[], PetscReal R1[],
                               PetscInt *steps, char *desc, size_t len)
{
  Ensemble        e;
  PetscReal       T;
  IntegratorStats st;
  char            v[32];

  PetscFunctionBeginUser;
  PetscCall(PetscSNPrintf(v, sizeof(v), "%g", (double)rtol));
  PetscCall(PetscOptionsSetValue(NULL, "-integ_ts_rtol", v));
  PetscCall(PetscOptionsSetValue(NULL, "-integ_ts_atol", v));
  PetscCall(EnsembleCreate(nb, fil, &e));
  PetscCall(EnsembleSetFromOptions(e));
  PetscCall(PetscOptionsClearValue(NULL, "-integ_ts_rtol"));
  PetscCall(PetscOptionsClearValue(NULL, "-integ_ts_atol"));
  PetscCall(FilamentGetPeriod(fil[0], &T));
  PetscCall(EnsembleIntegrate(e, 0, T, R0, R1));
  PetscCall(EnsembleGetStats(e, &st));
  if (desc) PetscCall(EnsembleGetDescription(e, desc, len));
  *steps = st.steps;
  PetscCall(EnsembleDestroy(&e));
  PetscFunctionReturn(0);
}

static PetscErrorCode Device(PetscInt N, PetscInt nb)
{
  Filament       *fc, *fg;
  PetscReal      *mu, *R0, *Rc, *Rg, *Ra, d = 0, da = 0, tol = 1e-7;
  const PetscInt  n = N * 2;
  PetscInt        sc, sg;
  PetscLogDouble  t0, t1, t2, t3;
  char            desc[256];

  PetscFunctionBeginUser;
  PetscCall(PetscMalloc7(nb, &fc, nb, &fg, nb, &mu, nb * n, &R0, nb * n, &Rc, nb * n, &Rg, nb * n, &Ra));
  for (PetscInt b = 0; b < nb; b++) mu[b] = 2e5 * PetscPowReal(8.0, b / (PetscReal)PetscMax(nb - 1, 1));
  PetscCall(MakeMembers(nb, mu, NULL, N, fc));
  PetscCall(PetscOptionsSetValue(NULL, "-mobility_type", "cuda"));
  PetscCall(MakeMembers(nb, mu, NULL, N, fg));
  PetscCall(PetscOptionsClearValue(NULL, "-mobility_type"));
  PetscCheck(fg[0]->ops == &FilamentOpsCUDA && fc[0]->ops != &FilamentOpsCUDA, PETSC_COMM_SELF, PETSC_ERR_PLIB,
             "the backends were not selected as asked");
  for (PetscInt b = 0; b < nb; b++) PetscCall(FilamentInitialState(fc[b], &R0[b * n]));
  PetscCall(PetscTime(&t0));
  PetscCall(Together(nb, fc, 5e-11, R0, Rc, &sc, NULL, 0));
  PetscCall(PetscTime(&t1));
  PetscCall(Together(nb, fg, 5e-11, R0, Rg, &sg, desc, sizeof(desc)));
  PetscCall(PetscTime(&t2));
  for (PetscInt b = 0; b < nb; b++) PetscCall(Alone(fg[b], 5e-11, 5e-11, &R0[b * n], &Ra[b * n], NULL));
  PetscCall(PetscTime(&t3));
  for (PetscInt b = 0; b < nb; b++) {
    d  = PetscMax(d, MaxDiff(n, &Rc[b * n], &Rg[b * n]));
    da = PetscMax(da, MaxDiff(n, &Ra[b * n], &Rg[b * n]));
  }
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "N = %" PetscInt_FMT ", %" PetscInt_FMT " members, one period: cpu ensemble %" PetscInt_FMT
                        " steps %.2f s; gpu (%s) %" PetscInt_FMT
                        " steps %.2f s; the members one by one on the gpu %.2f s\n",
                        N, nb, sc, t1 - t0, desc, sg, t2 - t1, t3 - t2));
  PetscCall(PetscPrintf(
      PETSC_COMM_SELF,
      "max |dR|: gpu ensemble vs cpu ensemble %.3e (tolerance %.1e); vs the members alone on the gpu %.3e\n", (double)d,
      (double)tol, (double)da));
  CHECK(sc == sg || d <= tol, "the gpu and cpu ensembles differ\n");
  CHECK(d <= tol, "gpu ensemble vs cpu ensemble: %g > %g\n", (double)d, (double)tol);
  for (PetscInt b = 0; b < nb; b++) {
    PetscCall(FilamentDestroy(&fc[b]));
    PetscCall(FilamentDestroy(&fg[b]));
  }
  PetscCall(PetscFree7(fc, fg, mu, R0, Rc, Rg, Ra));
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  const PetscInt  N = 24, nb = 3, n = N * 2;
  const PetscReal mu[3] = {2e5, 6e5, 1.5e6}, rtol = 1e-9;
  Filament        fil[3];
  PetscReal      *R0, *R1, *Ra, *Rref;
  PetscInt        steps, steps1;
  char            desc[256];

  PetscFunctionBeginUser;
  PetscCall(PetscInitialize(&argc, &argv, NULL, NULL));
  {
    PetscBool dev = PETSC_FALSE, have;
    PetscInt  Nd = 64, nbd = 4;
    PetscCall(PetscOptionsGetBool(NULL, NULL, "-test_device", &dev, NULL));
    PetscCall(PetscOptionsGetInt(NULL, NULL, "-test_N", &Nd, NULL));
    PetscCall(PetscOptionsGetInt(NULL, NULL, "-test_nb", &nbd, NULL));
    if (dev) {
      PetscCall(FilamentCUDAAvailable(&have));
      if (!have) {
        PetscCall(PetscPrintf(PETSC_COMM_SELF, "no CUDA device: skipped\n"));
        PetscCall(PetscFinalize());
        return 77;
      }
      PetscCall(Device(Nd, nbd));
      PetscCall(
          PetscPrintf(PETSC_COMM_SELF, "%s: %" PetscInt_FMT " failures\n", failures ? "FAILED" : "passed", failures));
      PetscCall(PetscFinalize());
      return failures ? 1 : 0;
    }
  }
  PetscCall(MakeMembers(nb, mu, NULL, N, fil));
  PetscCall(PetscMalloc4(nb * n, &R0, nb * n, &R1, nb * n, &Ra, nb * n, &Rref));
  for (PetscInt b = 0; b < nb; b++) PetscCall(FilamentInitialState(fil[b], &R0[b * n]));

  /* (a) */
  PetscCall(Together(1, &fil[1], rtol, &R0[n], &R1[n], &steps, desc, sizeof(desc)));
  PetscCall(Alone(fil[1], rtol, rtol, &R0[n], &Ra[n], &steps1));
  PetscCall(PetscPrintf(PETSC_COMM_SELF,
                        "(a) %s: %" PetscInt_FMT " steps, alone %" PetscInt_FMT " steps, max |dR| %.3e\n", desc, steps,
                        steps1, (double)MaxDiff(n, &R1[n], &Ra[n])));
  CHECK(steps == steps1, "(a) ensemble of one took %" PetscInt_FMT " steps, the Integrator %" PetscInt_FMT "\n", steps,
        steps1);
  CHECK(MaxDiff(n, &R1[n], &Ra[n]) <= 1e-13, "(a) ensemble of one differs from the Integrator by %g\n",
        (double)MaxDiff(n, &R1[n], &Ra[n]));

  /* (b) */
  PetscCall(Together(nb, fil, rtol, R0, R1, &steps, desc, sizeof(desc)));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "(b) %s: %" PetscInt_FMT " steps\n", desc, steps));
  for (PetscInt b = 0; b < nb; b++) {
    PetscReal ea, ee;
    PetscCall(Alone(fil[b], rtol, rtol, &R0[b * n], &Ra[b * n], &steps1));
    PetscCall(Alone(fil[b], 1e-13, 1e-13, &R0[b * n], &Rref[b * n], NULL));
    ea = MaxDiff(n, &Ra[b * n], &Rref[b * n]);
    ee = MaxDiff(n, &R1[b * n], &Rref[b * n]);
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "    member %" PetscInt_FMT " (mu %g): alone %" PetscInt_FMT
                          " steps, error %.3e; in the ensemble error %.3e\n",
                          b, (double)mu[b], steps1, (double)ea, (double)ee));
    CHECK(ee <= 2 * ea + 1e-12, "(b) member %" PetscInt_FMT ": error %g in the ensemble against %g alone\n", b,
          (double)ee, (double)ea);
    CHECK(steps >= steps1,
          "(b) the ensemble took %" PetscInt_FMT " steps, fewer than member %" PetscInt_FMT " alone (%" PetscInt_FMT
          ")\n",
          steps, b, steps1);
  }

  /* (c), only where the CUDA sources were built: the emulation runs their host code */
#if defined(ORBITFIND_HAVE_CUDA)
  {
    PetscReal d;
    PetscCall(PetscOptionsSetValue(NULL, "-integ_jacobian_type", "cuda"));
    PetscCall(PetscOptionsSetValue(NULL, "-integ_jacobian_emulate", "1"));
    PetscCall(Together(nb, fil, rtol, R0, Ra, &steps1, desc, sizeof(desc)));
    PetscCall(PetscOptionsClearValue(NULL, "-integ_jacobian_type"));
    PetscCall(PetscOptionsClearValue(NULL, "-integ_jacobian_emulate"));
    for (PetscInt b = 0; b < nb; b++) fil[b]->step_emulate = PETSC_FALSE;
    d = MaxDiff(nb * n, R1, Ra);
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "(c) %s: %" PetscInt_FMT " steps, against the host block LU max |dR| %.3e\n",
                          desc, steps1, (double)d));
    CHECK(d <= 1e-9, "(c) emulated device steps differ from the host block LU by %g\n", (double)d);
  }
#else
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "(c) skipped: built without CUDA, so there is no device step to emulate\n"));
#endif

  /* (d) */
  {
    Filament        g[2];
    const PetscReal mus[2] = {2e5, 2e5}, sig[2] = {0.75, 1.5}, mus2[2] = {1e4, 1e7};
    Ensemble        e;
    PetscErrorCode  ierr;
    const char     *msg;
    PetscReal       T;

    PetscCall(MakeMembers(2, mus, sig, N, g));
    PetscCall(EnsembleCreate(2, g, &e));
    PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, NULL));
    ierr = EnsembleSetFromOptions(e);
    PetscCall(PetscPopErrorHandler());
    PetscCall(PetscErrorMessage(ierr, NULL, (char **)&msg));
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "(d) different sigma: %s\n", msg ? msg : "(no error)"));
    CHECK(ierr && msg && strstr(msg, "member 1 differs from member 0 in the flow or sigma"),
          "(d) members of different sigma were not refused as such\n");
    PetscCall(EnsembleDestroy(&e));
    for (PetscInt b = 0; b < 2; b++) PetscCall(FilamentDestroy(&g[b]));

    PetscCall(MakeMembers(2, mus2, NULL, N, g));
    for (PetscInt b = 0; b < 2; b++) PetscCall(FilamentInitialState(g[b], &R0[b * n]));
    PetscCall(PetscOptionsSetValue(NULL, "-integ_max_strain", "1e-4"));
    PetscCall(EnsembleCreate(2, g, &e));
    PetscCall(EnsembleSetFromOptions(e));
    PetscCall(PetscOptionsClearValue(NULL, "-integ_max_strain"));
    PetscCall(FilamentGetPeriod(g[0], &T));
    PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, NULL));
    ierr = EnsembleIntegrate(e, 0, T, R0, R1);
    PetscCall(PetscPopErrorHandler());
    PetscCall(PetscErrorMessage(ierr, NULL, (char **)&msg));
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "(d) strain guard: %s\n", msg ? msg : "(no error)"));
    CHECK(ierr && msg && strstr(msg, "member 1 (mu 1e+07) has a bond strain"),
          "(d) the softest member's strain did not stop the ensemble with its name\n");
    PetscCall(EnsembleDestroy(&e));
    for (PetscInt b = 0; b < 2; b++) PetscCall(FilamentDestroy(&g[b]));
  }

  /* (e), for the one-period map and for the two-period map composed of two legs (p = 2, legs = 2) */
  for (PetscInt legs = 1; legs <= 2; legs++) {
    Filament   f;
    Integrator in;
    Strobe     st;
    PetscInt   m, nm0, nm1;
    PetscReal *x, *y, *v, *d0, *d1, dd = 0, dmax = 0;
    IntegratorStats s0, s1, s2;

    PetscCall(FilamentCreate(PETSC_COMM_SELF, &f));
    PetscCall(FilamentSetBeads(f, N, 2));
    PetscCall(FilamentSetFromOptions(f));
    PetscCall(FilamentSetMu(f, 4e5));
    PetscCall(FilamentSetUp(f));
    PetscCall(IntegratorCreate(f, &in));
    PetscCall(
        IntegratorSetFrame(in, INTEGRATOR_FRAME_LAB)); /* the Ensemble integrates in lab axes: compare like with like */
    PetscCall(IntegratorSetFromOptions(in));
    PetscCall(StrobeCreate(in, &st));
    PetscCall(StrobeSetOptionsPrefix(st, "orbit_")); /* the programs' -orbit_* map options */
    PetscCall(StrobeSetFromOptions(st));
    PetscCall(StrobeSetPeriods(st, legs));
    PetscCall(StrobeSetLegs(st, legs));
    PetscCall(StrobeGetSize(st, &m));
    PetscCall(PetscMalloc5(m, &x, m, &y, m, &v, m, &d0, m, &d1));
    PetscCall(FilamentInitialState(f, R0));
    PetscCall(StrobeFromPositions(st, R0, x));
    PetscCall(StrobeApply(st, x, y));
    for (PetscInt k = 0; k < m; k++) v[k] = PetscSinReal(1.0 + k);
    PetscCall(StrobeSetFDBatch(st, PETSC_FALSE));
    PetscCall(StrobeGetEvaluations(st, &nm0));
    PetscCall(IntegratorGetStats(in, &s0));
    PetscCall(StrobeDerivativeStep(st, v, 1e-5, d0));
    PetscCall(IntegratorGetStats(in, &s1));
    PetscCall(StrobeSetFDBatch(st, PETSC_TRUE));
    PetscCall(StrobeDerivativeStep(st, v, 1e-5, d1));
    PetscCall(IntegratorGetStats(in, &s2));
    PetscCall(StrobeGetEvaluations(st, &nm1));
    CHECK(s2.steps - s1.steps == s1.steps - s0.steps && s2.rhs - s1.rhs == s1.rhs - s0.rhs &&
              s2.jac - s1.jac == s1.jac - s0.jac && s2.solves - s1.solves == s1.solves - s0.solves,
          "(e) the integrator's totals count the batched replays as %" PetscInt_FMT " steps, %" PetscInt_FMT
          " RHS, %" PetscInt_FMT " Jacobians, %" PetscInt_FMT " solves; two replays: %" PetscInt_FMT ", %" PetscInt_FMT
          ", %" PetscInt_FMT ", %" PetscInt_FMT "\n",
          s2.steps - s1.steps, s2.rhs - s1.rhs, s2.jac - s1.jac, s2.solves - s1.solves, s1.steps - s0.steps,
          s1.rhs - s0.rhs, s1.jac - s0.jac, s1.solves - s0.solves);
    for (PetscInt k = 0; k < m; k++) {
      dd   = PetscMax(dd, PetscAbsReal(d0[k] - d1[k]));
      dmax = PetscMax(dmax, PetscAbsReal(d0[k]));
    }
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "(e) legs %" PetscInt_FMT ": central difference D F v (|D F v| %.3e): two replays vs one "
                                                    "ensemble of both sides, max difference %.3e; %" PetscInt_FMT
                          " map evaluations counted\n",
                          legs, (double)dmax, (double)dd, nm1 - nm0));
    CHECK(dd == 0 && dmax > 0,
          "(e) legs %" PetscInt_FMT ": the batched central difference differs from two replays by %g\n", legs,
          (double)dd);
    CHECK(nm1 - nm0 == 4, "(e) %" PetscInt_FMT " map evaluations counted for two central differences, expected 4\n",
          nm1 - nm0);
    PetscCall(PetscFree5(x, y, v, d0, d1));
    PetscCall(StrobeDestroy(&st));
    PetscCall(IntegratorDestroy(&in));
    PetscCall(FilamentDestroy(&f));
  }

  for (PetscInt b = 0; b < nb; b++) PetscCall(FilamentDestroy(&fil[b]));
  PetscCall(PetscFree4(R0, R1, Ra, Rref));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "%s: %" PetscInt_FMT " failures\n", failures ? "FAILED" : "passed", failures));
  PetscCall(PetscFinalize());
  return failures ? 1 : 0;
}

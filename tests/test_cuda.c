/* test_cuda: the CUDA right-hand side against the CPU oracle, FilamentVelocityBatch on both paths,
   to 1e-12 relative (max-norm of the difference over max-norm of V, per filament) on random, compressed
   (bead spacing 0.3..0.9 d), coiled, coincident-bead and initial-state chains, N in {3, 7, 64, 256,
   1000} (-sizes), dim 2 and 3, RPY and local drag, three flows, mixed batches, and ensembles of six different mu
   (FilamentVelocityEnsemble: one launch with per-filament stiffness). Exits 77 (skipped)
   without a device. -error_path: without CUDA or a device, asking for it must fail with PETSC_ERR_SUP.
   The oracle must be built with -ffp-contract=off: without flow, V of the smooth initial state is ill
   conditioned, and FMA contraction alone moves it by ~1e-11 (see the force comment in ofcuda.cu). */
#include <private/filamentimpl.h>
#include <petscmat.h>
#include <integrator.h>

static const char help[] = "Compares the CUDA and CPU filament right-hand sides.\n";

#define TEST_TOL 1e-12
#define TEST_SOLVE_TOL 1e-12 /* backward error of the device LU solve: a stable LU gives ~1e-15 (H100) */

/* Chains of several kinds, in units of the bond length a and bead diameter d:
   0 random walk (bonds 0.7..1.3 a), 1 compressed (spacing 0.3..0.9 d: neighbours and next neighbours
   overlap), 2 coil (bonds 0.5..1 a in random directions: non-neighbour overlaps), 3 nearly straight
   and far from the origin, 4 the solver's initial state, 5 a closed square whose fifth bead sits
   exactly on the first (a coincident non-neighbour pair). */
static PetscErrorCode MakeChain(Filament f, PetscRandom rnd, PetscInt kind, PetscReal R[])
{
  PetscInt  N, dim;
  PetscReal a, d, x[3], t[3] = {0.0, 1.0, 0.0};

  PetscFunctionBeginUser;
  PetscCall(FilamentGetBeads(f, &N, &dim));
  PetscCall(FilamentGetGeometry(f, &a, &d));
  if (kind == 4) {
    PetscCall(FilamentInitialState(f, R));
    PetscFunctionReturn(0);
  }
  for (PetscInt c = 0; c < 3; c++) PetscCall(PetscRandomGetValueReal(rnd, &x[c]));
  if (dim == 2) x[2] = 0.0;
  if (kind == 3) x[0] += 10.0;
  for (PetscInt i = 0; i < N; i++) {
    PetscReal len, turn, nrm = 0.0, u;

    if (kind == 5 && N >= 5 && i < 5) {
      const PetscReal sq[5][2] = {
        {0, 0},
        {1, 0},
        {1, 1},
        {0, 1},
        {0, 0}
      };
      for (PetscInt c = 0; c < dim; c++) R[i * dim + c] = c < 2 ? a * sq[i][c] : 0.0;
      if (i == 4) { /* carry on downwards from the corner */
        x[0] = x[2] = 0.0;
        x[1]        = -a;
        t[0]        = 0.0;
        t[1]        = -1.0;
      }
      continue;
    }
    for (PetscInt c = 0; c < dim; c++) R[i * dim + c] = x[c];
    PetscCall(PetscRandomGetValueReal(rnd, &u));
    switch (kind) {
    case 1:
      len  = d * (0.3 + 0.6 * u);
      turn = 0.3;
      break;
    case 2:
      len  = a * (0.5 + 0.5 * u);
      turn = 3.0;
      break;
    case 3:
      len  = a * (1.0 + 1e-3 * (u - 0.5));
      turn = 1e-3;
      break;
    default:
      len  = a * (0.7 + 0.6 * u);
      turn = 0.5;
    }
    for (PetscInt c = 0; c < dim; c++) {
      PetscCall(PetscRandomGetValueReal(rnd, &u));
      t[c] += turn * (2.0 * u - 1.0);
      nrm += t[c] * t[c];
    }
    nrm = PetscSqrtReal(nrm);
    for (PetscInt c = 0; c < dim; c++) {
      t[c] /= nrm;
      x[c] += len * t[c];
    }
  }
  PetscFunctionReturn(0);
}

/* Worst over the batch of max|V - Vref| / max|Vref|; a NaN anywhere counts as a failure. */
static PetscReal BatchError(PetscInt nb, PetscInt n, const PetscReal V[], const PetscReal Vref[])
{
  PetscReal worst = 0.0;

  for (PetscInt b = 0; b < nb; b++) {
    PetscReal e = 0.0, s = 0.0;
    for (PetscInt k = 0; k < n; k++) {
      const PetscReal dv = PetscAbsReal(V[b * n + k] - Vref[b * n + k]);
      if (!(dv <= e)) e = dv;
      s = PetscMax(s, PetscAbsReal(Vref[b * n + k]));
    }
    if (!(e / s <= worst)) worst = e / s;
  }
  return worst;
}

static PetscErrorCode CreateFilamentMu(PetscInt N, PetscInt dim, FilamentHydro hydro, FilamentFlow flow,
                                       FilamentMobilityType mob, PetscReal mu, Filament *f)
{
  PetscFunctionBeginUser;
  PetscCall(FilamentCreate(PETSC_COMM_SELF, f));
  PetscCall(FilamentSetBeads(*f, N, dim));
  PetscCall(FilamentSetParameters(*f, mu, 0.75, 16.0, 0.9961));
  PetscCall(FilamentSetHydro(*f, hydro));
  PetscCall(FilamentSetFlow(*f, flow));
  (*f)->mobtype = mob;
  PetscCall(FilamentSetUp(*f));
  PetscFunctionReturn(0);
}

static PetscErrorCode CreateFilament(PetscInt N, PetscInt dim, FilamentHydro hydro, FilamentFlow flow,
                                     FilamentMobilityType mob, Filament *f)
{
  PetscFunctionBeginUser;
  PetscCall(CreateFilamentMu(N, dim, hydro, flow, mob, 0.84e6, f));
  PetscFunctionReturn(0);
}

/* One (N, dim, hydro, flow) case: a mixed batch of 6, each filament alone, and for N <= 256 a batch of
   64 (the device picks a different launch shape for each of these). */
static PetscErrorCode CompareCase(PetscInt N, PetscInt dim, FilamentHydro hydro, FilamentFlow flow, PetscRandom rnd,
                                  PetscReal *worst)
{
  Filament        fc, fg;
  const PetscInt  n = N * dim, nbig = N <= 256 ? 64 : 6;
  const PetscReal t = 0.3; /* a forcing phase where the periodic shear is nonzero */
  PetscReal      *R, *Vc, *Vg;

  PetscFunctionBeginUser;
  PetscCall(CreateFilament(N, dim, hydro, flow, FILAMENT_MOBILITY_CPU, &fc));
  PetscCall(CreateFilament(N, dim, hydro, flow, FILAMENT_MOBILITY_CUDA, &fg));
  /* otherwise the comparison could pass by comparing the CPU with itself */
  PetscCheck(fc->ops != &FilamentOpsCUDA, PETSC_COMM_SELF, PETSC_ERR_PLIB, "mobility type cpu selected the CUDA path");
  PetscCheck(fg->ops == &FilamentOpsCUDA && fg->cuda, PETSC_COMM_SELF, PETSC_ERR_PLIB,
             "mobility type cuda did not set up the CUDA path");
  PetscCall(PetscMalloc3(nbig * n, &R, nbig * n, &Vc, nbig * n, &Vg));
  for (PetscInt b = 0; b < nbig; b++) PetscCall(MakeChain(fc, rnd, b % 6, &R[b * n]));

  *worst = 0.0;
  PetscCall(FilamentVelocityBatch(fc, nbig, t, R, Vc));
  for (PetscInt k = 0; k < nbig * n; k++) Vg[k] = PETSC_MAX_REAL; /* poison: unwritten entries fail */
  PetscCall(FilamentVelocityBatch(fg, nbig, t, R, Vg));
  *worst = PetscMax(*worst, BatchError(nbig, n, Vg, Vc));
  if (nbig > 6) {
    for (PetscInt k = 0; k < 6 * n; k++) Vg[k] = PETSC_MAX_REAL;
    PetscCall(FilamentVelocityBatch(fg, 6, t, R, Vg));
    *worst = PetscMax(*worst, BatchError(6, n, Vg, Vc));
  }
  for (PetscInt b = 0; b < 6; b++) {
    for (PetscInt k = 0; k < n; k++) Vg[k] = PETSC_MAX_REAL;
    PetscCall(FilamentVelocityBatch(fg, 1, t, &R[b * n], Vg));
    *worst = PetscMax(*worst, BatchError(1, n, Vg, &Vc[b * n]));
  }
  { /* an ensemble: the six chains with six different mu, each filament's stiffness in the one launch (twice: the
       second call finds the stiffness already on the device) */
    Filament ec[6], eg[6];
    for (PetscInt b = 0; b < 6; b++) {
      PetscCall(CreateFilamentMu(N, dim, hydro, flow, FILAMENT_MOBILITY_CPU, 1e4 * PetscPowReal(10, 0.6 * b), &ec[b]));
      PetscCall(CreateFilamentMu(N, dim, hydro, flow, FILAMENT_MOBILITY_CUDA, 1e4 * PetscPowReal(10, 0.6 * b), &eg[b]));
    }
    PetscCall(FilamentVelocityEnsemble(6, ec, t, R, Vc));
    for (PetscInt rep = 0; rep < 2; rep++) {
      for (PetscInt k = 0; k < 6 * n; k++) Vg[k] = PETSC_MAX_REAL;
      PetscCall(FilamentVelocityEnsemble(6, eg, t, R, Vg));
      *worst = PetscMax(*worst, BatchError(6, n, Vg, Vc));
    }
    for (PetscInt b = 0; b < 6; b++) {
      PetscCall(FilamentDestroy(&ec[b]));
      PetscCall(FilamentDestroy(&eg[b]));
    }
  }
  PetscCall(PetscFree3(R, Vc, Vg));
  PetscCall(FilamentDestroy(&fc));
  PetscCall(FilamentDestroy(&fg));
  PetscFunctionReturn(0);
}

#if defined(ORBITFIND_HAVE_CUDA)
/* The CPU oracle of the implicit step's matrix: P = shift I - J of order n + 1 from FilamentVelocityJacobian(), with
   the time column -(dG/dt) R and a zero time row, as the integrator's IJacobian builds it (src/integrator.c). */
static PetscErrorCode StepMatrixCPU(Filament f, PetscReal t, const PetscReal R[], PetscReal shift, PetscReal P[])
{
  const PetscInt n = f->N * f->dim, ld = n + 1, dim = f->dim;
  PetscReal      dG[9];

  PetscFunctionBeginUser;
  PetscCall(FilamentVelocityJacobian(f, t, R, ld, P));
  PetscCall(FilamentFlowGradientRate(f, t, dG));
  for (PetscInt k = 0; k < n; k++)
    for (PetscInt i = 0; i < n; i++) P[k * ld + i] = -P[k * ld + i];
  for (PetscInt i = 0; i < f->N; i++)
    for (PetscInt r = 0; r < dim; r++) {
      PetscReal s = 0;
      for (PetscInt c = 0; c < dim; c++) s += dG[r * 3 + c] * R[i * dim + c];
      P[n * ld + i * dim + r] = -s;
    }
  for (PetscInt k = 0; k <= n; k++) P[k * ld + n] = 0;
  for (PetscInt k = 0; k <= n; k++) P[k * ld + k] += shift;
  PetscFunctionReturn(0);
}

/* Normwise backward error of x as a solution of A x = b, A dense column-major m x m:
   |A x - b|_inf / (|A|_inf |x|_inf + |b|_inf) */
static PetscReal BackwardError(PetscInt m, const PetscReal A[], const PetscReal x[], const PetscReal b[])
{
  PetscReal r = 0, an = 0, xn = 0, bn = 0;
  for (PetscInt i = 0; i < m; i++) {
    PetscReal ri = -b[i], ai = 0;
    for (PetscInt j = 0; j < m; j++) {
      ri += A[j * m + i] * x[j];
      ai += PetscAbsReal(A[j * m + i]);
    }
    if (!(PetscAbsReal(ri) <= r)) r = PetscAbsReal(ri); /* a NaN fails */
    an = PetscMax(an, ai);
    xn = PetscMax(xn, PetscAbsReal(x[i]));
    bn = PetscMax(bn, PetscAbsReal(b[i]));
  }
  return r / (an * xn + bn);
}

static PetscReal MatrixError(PetscInt m, const PetscReal P[], const PetscReal Pref[])
{
  PetscReal e = 0, s = 0;
  for (PetscInt k = 0; k < m; k++) {
    const PetscReal d = PetscAbsReal(P[k] - Pref[k]);
    if (!(d <= e)) e = d; /* a NaN fails */
    s = PetscMax(s, PetscAbsReal(Pref[k]));
  }
  return e / s;
}

/* x = P^{-1} b by the device step (factored already) against PETSc's LU of the CPU's Pref: the device solve's backward
   error bdev, PETSc's bref, and their solutions' relative difference */
static PetscErrorCode SolveAgainstPETSc(Filament f, PetscInt m, const PetscReal Pref[], PetscRandom rnd, PetscReal b[],
                                        PetscReal x[], PetscReal *bdev, PetscReal *bref, PetscReal *diff)
{
  Mat                A, F;
  Vec                vb, vx;
  IS                 row, col;
  const PetscScalar *xr;
  PetscReal          e = 0, s = 0;

  PetscFunctionBeginUser;
  for (PetscInt k = 0; k < m; k++) PetscCall(PetscRandomGetValueReal(rnd, &b[k]));
  PetscCall(FilamentCUDAStepSolve(f, b, x));
  PetscCall(MatCreateSeqDense(PETSC_COMM_SELF, m, m, (PetscScalar *)Pref, &A));
  PetscCall(MatGetOrdering(A, MATORDERINGNATURAL, &row, &col));
  PetscCall(MatGetFactor(A, MATSOLVERPETSC, MAT_FACTOR_LU, &F));
  PetscCall(MatLUFactorSymbolic(F, A, row, col, NULL));
  PetscCall(MatLUFactorNumeric(F, A, NULL));
  PetscCall(VecCreateSeqWithArray(PETSC_COMM_SELF, 1, m, b, &vb));
  PetscCall(VecDuplicate(vb, &vx));
  PetscCall(MatSolve(F, vb, vx));
  PetscCall(VecGetArrayRead(vx, &xr));
  for (PetscInt k = 0; k < m; k++) {
    const PetscReal dk = PetscAbsReal(x[k] - xr[k]);
    if (!(dk <= e)) e = dk;
    s = PetscMax(s, PetscAbsReal(xr[k]));
  }
  *bdev = BackwardError(m, Pref, x, b);
  *bref = BackwardError(m, Pref, xr, b);
  *diff = e / s;
  PetscCall(VecRestoreArrayRead(vx, &xr));
  PetscCall(VecDestroy(&vb));
  PetscCall(VecDestroy(&vx));
  PetscCall(ISDestroy(&row));
  PetscCall(ISDestroy(&col));
  PetscCall(MatDestroy(&F));
  PetscCall(MatDestroy(&A));
  PetscFunctionReturn(0);
}

/* The step matrix of the kernels (device, or their code on the host) against the CPU's, for 6 chains x 2 shifts; and
   with each solver, a solve at the shift 1e3 and at two shifts 1e-6 and 2e-6 relative away (the inverse solver's
   Newton-Schulz updates, which must serve them), each against PETSc's LU. The solutions differ by up to cond(P) x
   rounding (1.3e-10 at N = 256 on an H100): the test is the device solve's backward error, which a stable LU keeps
   at ~n eps whatever cond(P). */
static PetscErrorCode CompareStep(PetscInt N, PetscInt dim, FilamentHydro hydro, FilamentFlow flow, PetscRandom rnd,
                                  PetscBool host, PetscReal *worst, PetscReal *worst_solve, PetscReal *worst_diff,
                                  PetscBool *solve_fail)
{
  Filament        f;
  const PetscInt  n = N * dim, m = (n + 1) * (n + 1);
  const PetscReal t = 0.3, shifts[2] = {0, 1e3}, near[3] = {1e3, 1e3 + 1e-3, 1e3 + 2e-3};
  PetscReal      *R, *P, *Pref, *b, *x;

  PetscFunctionBeginUser;
  PetscCall(CreateFilament(N, dim, hydro, flow, FILAMENT_MOBILITY_CPU, &f));
  f->step_emulate = host;
  PetscCall(PetscMalloc5(n, &R, m, &P, m, &Pref, n + 1, &b, n + 1, &x));
  *worst = *worst_solve = *worst_diff = 0;
  *solve_fail = PETSC_FALSE;
  for (PetscInt kind = 0; kind < 6; kind++) {
    PetscCall(MakeChain(f, rnd, kind, R));
    for (PetscInt is = 0; is < 2; is++) {
      PetscCall(StepMatrixCPU(f, t, R, shifts[is], Pref));
      for (PetscInt k = 0; k < m; k++) P[k] = PETSC_MAX_REAL; /* poison: unwritten entries fail */
      PetscCall(FilamentCUDAStepAssemble(f, t, R, shifts[is])); /* host: the kernels' code run on the host */
      PetscCall(FilamentCUDAStepGetMatrix(f, P));
      {
        const PetscReal e = MatrixError(m, P, Pref);
        if (!(e <= *worst)) *worst = PetscIsNanReal(e) ? PETSC_MAX_REAL : e;
      }
    }
    for (PetscInt solver = 0; solver < 2; solver++) {
      FilamentStepStats st;
      PetscCall(FilamentCUDAStepSetSolver(f, solver ? FILAMENT_STEP_SOLVER_INVERSE : FILAMENT_STEP_SOLVER_LU));
      for (PetscInt is = 0; is < 3; is++) {
        PetscBool singular;
        PetscReal bdev, bref, diff;
        PetscCall(StepMatrixCPU(f, t, R, near[is], Pref));
        PetscCall(FilamentCUDAStepAssemble(f, t, R, near[is]));
        PetscCall(FilamentCUDAStepFactor(f, &singular));
        PetscCheck(!singular, PETSC_COMM_SELF, PETSC_ERR_PLIB, "the device step found P singular at shift %g",
                   (double)near[is]);
        PetscCall(SolveAgainstPETSc(f, n + 1, Pref, rnd, b, x, &bdev, &bref, &diff));
        if (!(bdev <= PetscMax(TEST_SOLVE_TOL, 10 * bref))) *solve_fail = PETSC_TRUE;
        if (!(bdev <= *worst_solve)) *worst_solve = bdev;
        if (!(diff <= *worst_diff)) *worst_diff = diff;
      }
      PetscCall(FilamentCUDAStepGetStats(f, &st));
      if (solver && (st.fresh != 1 || st.updates < 3 || st.fallbacks)) {
        *solve_fail = PETSC_TRUE;
        PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                              "FAIL inverse solver, chain %" PetscInt_FMT ": %" PetscInt64_FMT
                              " inverses from an LU (expected 1), %" PetscInt64_FMT " updates (>= 3), %" PetscInt64_FMT
                              " solves by the LU (0)\n",
                              kind, st.fresh, st.updates, st.fallbacks));
      }
    }
  }
  PetscCall(PetscFree5(R, P, Pref, b, x));
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

/* All (N, dim, hydro, flow) cases of the step matrix; returns the number of failures. */
static PetscErrorCode StepCases(PetscBool host, const PetscInt Ns[], PetscInt nN, PetscRandom rnd, PetscInt *nfail)
{
  const FilamentHydro hydros[] = {FILAMENT_HYDRO_RPY, FILAMENT_HYDRO_LOCAL};
  const FilamentFlow  flows[]  = {FILAMENT_FLOW_NONE, FILAMENT_FLOW_PERIODIC, FILAMENT_FLOW_EXTENSION};
  PetscReal           wa = 0, ws = 0, wd = 0;
  PetscInt            ncase = 0;

  PetscFunctionBeginUser;
  *nfail = 0;
  for (PetscInt in = 0; in < nN; in++)
    for (PetscInt dim = 2; dim <= 3; dim++)
      for (size_t ih = 0; ih < 2; ih++)
        for (size_t iflow = 0; iflow < 3; iflow++) {
          PetscReal w, wsol, wdiff;
          PetscBool sfail;
          if (Ns[in] > 256) continue; /* the dense oracle is O(N^3) memory traffic */
          PetscCall(CompareStep(Ns[in], dim, hydros[ih], flows[iflow], rnd, host, &w, &wsol, &wdiff, &sfail));
          ncase++;
          wa = PetscMax(wa, w);
          ws = PetscMax(ws, wsol);
          wd = PetscMax(wd, wdiff);
          if (!(w <= TEST_TOL) || sfail) {
            (*nfail)++;
            PetscCall(PetscPrintf(
                PETSC_COMM_WORLD,
                "FAIL step matrix (%s) N %" PetscInt_FMT " dim %" PetscInt_FMT
                " %s flow %s: matrix %g (tolerance %g), solve backward error %g (tolerance %g or 10x PETSc's)\n",
                host ? "host" : "device", Ns[in], dim, FilamentHydros[hydros[ih]], FilamentFlows[flows[iflow]],
                (double)w, TEST_TOL, (double)wsol, TEST_SOLVE_TOL));
          }
        }
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "test_cuda: step matrix (%s): %" PetscInt_FMT
                        " cases x 6 chains x 2 shifts, largest relative difference %g (tolerance 1e-12), %" PetscInt_FMT
                        " failure(s)\n",
                        host ? "kernel code on the host" : "device", ncase, (double)wa, *nfail));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "test_cuda: %s solves (LU and inverse): largest backward error %g (tolerance %g or 10x "
                        "PETSc's), largest difference from PETSc's solutions %g relative\n",
                        host ? "host-run device step" : "device", (double)ws, TEST_SOLVE_TOL, (double)wd));
  PetscFunctionReturn(0);
}
#endif

/* Keeps the first message of an error so the error-path test can check its text. */
static PetscErrorCode RecordError(MPI_Comm comm, int line, const char *fun, const char *file, PetscErrorCode n,
                                  PetscErrorType p, const char *mess, void *ctx)
{
  char *buf = (char *)ctx;

  (void)comm;
  (void)line;
  (void)fun;
  (void)file;
  if (p == PETSC_ERROR_INITIAL && mess) PetscStrncpy(buf, mess, 512);
  return n;
}

/* Runs fn(f) under RecordError and checks that it fails with PETSC_ERR_SUP and a message containing expect. */
static PetscErrorCode ExpectFailure(Filament f, PetscErrorCode (*fn)(Filament), const char *what, const char *expect)
{
  char           msg[512] = "";
  char          *hit;
  PetscErrorCode ierr;

  PetscFunctionBeginUser;
  PetscCall(PetscPushErrorHandler(RecordError, msg));
  ierr = fn(f);
  PetscCall(PetscPopErrorHandler());
  PetscCheck(ierr == PETSC_ERR_SUP, PETSC_COMM_SELF, PETSC_ERR_PLIB,
             "%s without a CUDA device returned %d, expected PETSC_ERR_SUP (%d)", what, (int)ierr, (int)PETSC_ERR_SUP);
  PetscCall(PetscStrstr(msg, expect, &hit));
  PetscCheck(hit, PETSC_COMM_SELF, PETSC_ERR_PLIB, "%s: error message \"%s\" does not say \"%s\"", what, msg, expect);
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "%s: PETSC_ERR_SUP, \"%s\"\n", what, msg));
  PetscFunctionReturn(0);
}

/* An integrator asked for the device step on a machine or build without it */
static PetscErrorCode IntegratorWithDeviceStep(Filament f)
{
  Integrator in;

  PetscFunctionBeginUser;
  f->mobtype = FILAMENT_MOBILITY_CPU;
  PetscCall(IntegratorCreate(f, &in));
  PetscCall(PetscOptionsSetValue(NULL, "-integ_jacobian_type", "cuda"));
  PetscCall(IntegratorSetFromOptions(in));
  PetscCall(PetscOptionsClearValue(NULL, "-integ_jacobian_type"));
  PetscCall(IntegratorSetUp(in)); /* where the backends are resolved: fails without a GPU */
  PetscCall(IntegratorDestroy(&in));
  PetscFunctionReturn(0);
}

static PetscErrorCode ErrorPath(void)
{
  Filament f;
#if defined(ORBITFIND_HAVE_CUDA)
  const char *backend = "no CUDA device is visible";
#else
  const char *backend = "built without CUDA";
#endif

  PetscFunctionBeginUser;
  PetscCall(FilamentCreate(PETSC_COMM_SELF, &f));
  PetscCall(FilamentSetBeads(f, 16, 2));
  f->mobtype = FILAMENT_MOBILITY_CUDA;
  PetscCall(ExpectFailure(f, FilamentSetUp, "FilamentSetUp with mobility type cuda", "-mobility_type cuda"));
  PetscCall(ExpectFailure(f, FilamentOpsCUDA.setup, "FilamentOpsCUDA.setup", backend));
  PetscCall(ExpectFailure(f, IntegratorWithDeviceStep, "IntegratorSetFromOptions with -integ_jacobian_type cuda",
                          "-integ_jacobian_type cuda: no CUDA device is visible"));
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  const FilamentHydro hydros[] = {FILAMENT_HYDRO_RPY, FILAMENT_HYDRO_LOCAL};
  const FilamentFlow  flows[]  = {FILAMENT_FLOW_NONE, FILAMENT_FLOW_PERIODIC, FILAMENT_FLOW_EXTENSION};
  PetscBool           avail, error_path = PETSC_FALSE, step_host = PETSC_FALSE, set;
  PetscRandom         rnd;
  PetscInt            Ns[16] = {3, 7, 64, 256, 1000}, nN = 5, nmax = 16, nfail = 0, ncase = 0;
  PetscReal           worst_all = 0.0;

  PetscCall(PetscInitialize(&argc, &argv, NULL, help));
  PetscOptionsBegin(PETSC_COMM_WORLD, NULL, "CUDA right-hand side test", NULL);
  PetscCall(PetscOptionsBool("-error_path", "Check the failure when CUDA is asked for but absent", NULL, error_path,
                             &error_path, NULL));
  PetscCall(PetscOptionsBool("-step_host",
                             "Only the implicit step's matrix, with the kernels' code run on the host (no GPU needed)",
                             NULL, step_host, &step_host, NULL));
  PetscCall(PetscOptionsIntArray("-sizes", "Bead numbers N to compare (at most 16)", NULL, Ns, &nmax, &set));
  PetscOptionsEnd();
  if (set) nN = nmax;
  for (PetscInt in = 0; in < nN; in++)
    PetscCheck(Ns[in] >= 3, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE, "-sizes: N = %" PetscInt_FMT " must be >= 3",
               Ns[in]);
  PetscCall(FilamentCUDAAvailable(&avail));
  if (step_host) {
#if defined(ORBITFIND_HAVE_CUDA)
    PetscCall(PetscRandomCreate(PETSC_COMM_SELF, &rnd));
    PetscCall(PetscRandomSetInterval(rnd, 0.0, 1.0));
    PetscCall(PetscRandomSetSeed(rnd, 20261218));
    PetscCall(PetscRandomSeed(rnd));
    PetscCall(StepCases(PETSC_TRUE, Ns, nN, rnd, &nfail));
    PetscCall(PetscRandomDestroy(&rnd));
    PetscCall(PetscFinalize());
    return nfail ? 1 : 0;
#else
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "test_cuda: built without CUDA: skipped\n"));
    PetscCall(PetscFinalize());
    return 77;
#endif
  }
  if (error_path == avail) { /* each mode needs the opposite machine */
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "test_cuda: %s: skipped\n",
                          avail ? "a CUDA device is present" : "no CUDA device"));
    PetscCall(PetscFinalize());
    return 77;
  }
  if (error_path) {
    PetscCall(ErrorPath());
    PetscCall(PetscFinalize());
    return 0;
  }

  PetscCall(PetscRandomCreate(PETSC_COMM_SELF, &rnd));
  PetscCall(PetscRandomSetInterval(rnd, 0.0, 1.0));
  PetscCall(PetscRandomSetSeed(rnd, 20261214));
  PetscCall(PetscRandomSeed(rnd));
  for (PetscInt in = 0; in < nN; in++)
    for (PetscInt dim = 2; dim <= 3; dim++)
      for (size_t ih = 0; ih < 2; ih++)
        for (size_t iflow = 0; iflow < 3; iflow++) {
          PetscReal worst = 0.0;
          PetscCall(CompareCase(Ns[in], dim, hydros[ih], flows[iflow], rnd, &worst));
          worst_all = PetscMax(worst_all, worst);
          ncase++;
          if (!(worst <= TEST_TOL)) {
            nfail++;
            PetscCall(PetscPrintf(
                PETSC_COMM_WORLD,
                "FAIL N %" PetscInt_FMT " dim %" PetscInt_FMT " %s flow %s: relative difference %g > %g\n", Ns[in], dim,
                FilamentHydros[hydros[ih]], FilamentFlows[flows[iflow]], (double)worst, TEST_TOL));
          }
        }
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "test_cuda: %" PetscInt_FMT " cases, largest relative difference %s 1e-12, %" PetscInt_FMT
                        " failure(s)\n",
                        ncase, worst_all <= TEST_TOL ? "<=" : ">", nfail));
#if defined(ORBITFIND_HAVE_CUDA)
  {
    PetscInt nstep;
    PetscCall(StepCases(PETSC_FALSE, Ns, nN, rnd, &nstep));
    nfail += nstep;
  }
  #endif
  PetscCall(PetscRandomDestroy(&rnd));
  PetscCall(PetscFinalize());
  return nfail ? 1 : 0;
}

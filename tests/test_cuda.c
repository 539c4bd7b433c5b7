/* test_cuda: the CUDA right-hand side against the CPU oracle, FilamentVelocityBatch on both paths,
   to 1e-12 relative (max-norm of the difference over max-norm of V, per filament) on random, compressed
   (bead spacing 0.3..0.9 d), coiled, coincident-bead and initial-state chains, N in {3, 7, 64, 256,
   1000} (-sizes), dim 2 and 3, RPY and local drag, three flows, mixed batches. Exits 77 (skipped)
   without a device. -error_path: without CUDA or a device, asking for it must fail with PETSC_ERR_SUP.
   The oracle must be built with -ffp-contract=off: without flow, V of the smooth initial state is ill
   conditioned, and FMA contraction alone moves it by ~1e-11 (see the force comment in ofcuda.cu). */
#include <private/filamentimpl.h>

static const char help[] = "Compares the CUDA and CPU filament right-hand sides.\n";

#define TEST_TOL 1e-12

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

static PetscErrorCode CreateFilament(PetscInt N, PetscInt dim, FilamentHydro hydro, FilamentFlow flow, FilamentMobilityType mob, Filament *f)
{
  PetscFunctionBeginUser;
  PetscCall(FilamentCreate(PETSC_COMM_SELF, f));
  PetscCall(FilamentSetBeads(*f, N, dim));
  PetscCall(FilamentSetParameters(*f, 0.84e6, 0.75, 16.0, 0.9961));
  PetscCall(FilamentSetHydro(*f, hydro));
  PetscCall(FilamentSetFlow(*f, flow));
  (*f)->mobtype = mob;
  PetscCall(FilamentSetUp(*f));
  PetscFunctionReturn(0);
}

/* One (N, dim, hydro, flow) case: a mixed batch of 6, each filament alone, and for N <= 256 a batch of
   64 (the device picks a different launch shape for each of these). */
static PetscErrorCode CompareCase(PetscInt N, PetscInt dim, FilamentHydro hydro, FilamentFlow flow, PetscRandom rnd, PetscReal *worst)
{
  Filament        fc, fg;
  const PetscInt  n = N * dim, nbig = N <= 256 ? 64 : 6;
  const PetscReal t = 0.3; /* a forcing phase where the periodic shear is nonzero */
  PetscReal      *R, *Vc, *Vg;

  PetscFunctionBeginUser;
  PetscCall(CreateFilament(N, dim, hydro, flow, FILAMENT_MOBILITY_CPU, &fc));
  PetscCall(CreateFilament(N, dim, hydro, flow, FILAMENT_MOBILITY_CUDA, &fg));
  /* otherwise the comparison could pass by comparing the CPU with itself */
  PetscCheck(!fc->use_cuda, PETSC_COMM_SELF, PETSC_ERR_PLIB, "mobility type cpu selected the CUDA path");
  PetscCheck(fg->use_cuda && fg->cuda, PETSC_COMM_SELF, PETSC_ERR_PLIB, "mobility type cuda did not set up the CUDA path");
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
  PetscCall(PetscFree3(R, Vc, Vg));
  PetscCall(FilamentDestroy(&fc));
  PetscCall(FilamentDestroy(&fg));
  PetscFunctionReturn(0);
}

/* Keeps the first message of an error so the error-path test can check its text. */
static PetscErrorCode RecordError(MPI_Comm comm, int line, const char *fun, const char *file, PetscErrorCode n, PetscErrorType p, const char *mess, void *ctx)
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
  PetscCheck(ierr == PETSC_ERR_SUP, PETSC_COMM_SELF, PETSC_ERR_PLIB, "%s without a CUDA device returned %d, expected PETSC_ERR_SUP (%d)", what, (int)ierr, (int)PETSC_ERR_SUP);
  PetscCall(PetscStrstr(msg, expect, &hit));
  PetscCheck(hit, PETSC_COMM_SELF, PETSC_ERR_PLIB, "%s: error message \"%s\" does not say \"%s\"", what, msg, expect);
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "%s: PETSC_ERR_SUP, \"%s\"\n", what, msg));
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
  PetscCall(ExpectFailure(f, FilamentCUDASetUp, "FilamentCUDASetUp", backend));
  PetscCall(FilamentDestroy(&f));
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  const FilamentHydro hydros[] = {FILAMENT_HYDRO_RPY, FILAMENT_HYDRO_LOCAL};
  const FilamentFlow  flows[]  = {FILAMENT_FLOW_NONE, FILAMENT_FLOW_PERIODIC, FILAMENT_FLOW_EXTENSION};
  PetscBool           avail, error_path = PETSC_FALSE, set;
  PetscRandom         rnd;
  PetscInt            Ns[16] = {3, 7, 64, 256, 1000}, nN = 5, nmax = 16, nfail = 0, ncase = 0;
  PetscReal           worst_all = 0.0;

  PetscCall(PetscInitialize(&argc, &argv, NULL, help));
  PetscOptionsBegin(PETSC_COMM_WORLD, NULL, "CUDA right-hand side test", NULL);
  PetscCall(PetscOptionsBool("-error_path", "Check the failure when CUDA is asked for but absent", NULL, error_path, &error_path, NULL));
  PetscCall(PetscOptionsIntArray("-sizes", "Bead numbers N to compare (at most 16)", NULL, Ns, &nmax, &set));
  PetscOptionsEnd();
  if (set) nN = nmax;
  for (PetscInt in = 0; in < nN; in++) PetscCheck(Ns[in] >= 3, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE, "-sizes: N = %" PetscInt_FMT " must be >= 3", Ns[in]);
  PetscCall(FilamentCUDAAvailable(&avail));
  if (error_path == avail) { /* each mode needs the opposite machine */
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "test_cuda: %s: skipped\n", avail ? "a CUDA device is present" : "no CUDA device"));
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
            PetscCall(PetscPrintf(PETSC_COMM_WORLD, "FAIL N %" PetscInt_FMT " dim %" PetscInt_FMT " %s flow %s: relative difference %g > %g\n", Ns[in], dim, FilamentHydros[hydros[ih]], FilamentFlows[flows[iflow]], (double)worst, TEST_TOL));
          }
        }
  PetscCall(PetscRandomDestroy(&rnd));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "test_cuda: %" PetscInt_FMT " cases, largest relative difference %s 1e-12, %" PetscInt_FMT " failure(s)\n", ncase, worst_all <= TEST_TOL ? "<=" : ">", nfail));
  PetscCall(PetscFinalize());
  return nfail ? 1 : 0;
}

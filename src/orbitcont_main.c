/* orbitcont: continuation of orbit branches in mu. The first orbit is found as orbitfind finds it (-orbit_guess,
   unprefixed SNES options) or read from a branch file (-cont_restart); the continuation's options are -cont_*.
   With -cont_starts a,b,... and mpiexec -n k, start i runs on rank i mod k (own objects, own output file). */
#include <orbit.h>
#include <continuation.h>
#include <io.h>
#include <private/options.h>
#include <private/program.h>

static const char help[] =
    "orbitcont: continuation of periodic orbits of an elastic filament in mu, with bifurcations.\n"
    "  orbitcont -p 1 -mu 1e5 -orbit_guess straight -cont_mu_max 1e6 -o branch.h5\n"
    "  mpiexec -n 2 orbitcont -cont_starts straight,evolve:20 -o branch.h5   (branch-0.h5, branch-1.h5)\n";

/* path.h5 -> path-<i>.h5 */
static PetscErrorCode OutputName(const char *out, PetscInt i, PetscInt nstarts, char *path, size_t len)
{
  const char *dot;

  PetscFunctionBeginUser;
  if (nstarts == 1 || !out[0]) {
    PetscCall(PetscStrncpy(path, out, len));
    PetscFunctionReturn(0);
  }
  dot = strrchr(out, '.');
  if (dot && !strcmp(dot, ".h5")) PetscCall(PetscSNPrintf(path, len, "%.*s-%d.h5", (int)(dot - out), out, (int)i));
  else PetscCall(PetscSNPrintf(path, len, "%s-%d", out, (int)i));
  PetscFunctionReturn(0);
}

/* SIGINT/SIGTERM in a point's Newton iterations or linear solves (IOSNESStopOnSignal): the run stops there, and the
   branch file keeps every point done (the continuation rewrites it after each). A point takes minutes at N = 256, so
   waiting for it to end (the check after each point) could outlast a scheduler's grace time. */
static PetscErrorCode StopContinuation(void *ctx, int sig)
{
  Continuation cont = (Continuation)ctx;
  const char  *path;
  PetscBool    fell;
  PetscInt     n;

  PetscFunctionBeginUser;
  PetscCall(ContinuationGetOutput(cont, &path, &fell));
  PetscCall(ContinuationGetPointCount(cont, &n));
  PetscCheck(n > 0, PETSC_COMM_SELF, PETSC_ERR_SIG,
             "interrupted by %s in a Newton iteration or linear solve, before the branch's first point: %s not written",
             IOSignalName(sig), path);
  SETERRQ(PETSC_COMM_SELF, PETSC_ERR_SIG,
          "interrupted by %s in a Newton iteration or linear solve: %s holds the branch's %" PetscInt_FMT
          " points so far (go on with -cont_restart %s:%" PetscInt_FMT ")",
          IOSignalName(sig), path, n, path, n - 1);
}

/* every object the program owns: ProgramDestroy destroys them at its end and, through IOProgramMain, after an
   error (each Destroy takes an object that is NULL or only partly set up) */
typedef struct {
  ProgramMap   map;
  Continuation cont;       /* the branch of the start being run */
  Orbit        orbit;      /* its starting orbit, while it is solved */
  char        *starts[16]; /* -cont_starts (NULL where not given) */
} ProgramCtx;

static PetscErrorCode ProgramDestroy(void *ctx)
{
  ProgramCtx *c = (ProgramCtx *)ctx;

  PetscFunctionBeginUser;
  PetscCall(OrbitDestroy(&c->orbit));
  PetscCall(ContinuationDestroy(&c->cont));
  for (size_t i = 0; i < sizeof(c->starts) / sizeof(c->starts[0]); i++) PetscCall(PetscFree(c->starts[i]));
  PetscCall(ProgramMapDestroy(&c->map));
  PetscFunctionReturn(0);
}

static int ProgramMain(int argc, char **argv, void *ctx)
{
  ProgramCtx  *c       = (ProgramCtx *)ctx;
  StrobeFDType central = STROBE_FD_CENTRAL;
  PetscInt     p = 1, nstarts = 16;
  char         out[PETSC_MAX_PATH_LEN] = "", restart[PETSC_MAX_PATH_LEN] = "", **starts = c->starts;
  PetscBool    overwrite = PETSC_FALSE, quiet = PETSC_FALSE, has_restart, has_starts, want_help;
  PetscMPIInt  rank, size;
  PetscReal    mu;
  int          status = 0;

  PetscFunctionBeginUser;
  PetscCall(SlepcInitialize(&argc, &argv, NULL, help));
  PetscCall(IOPushProgramErrorHandler("orbitcont")); /* one line for a bad option or file */
  setvbuf(stdout, NULL, _IOLBF, 0); /* a run's report reaches a redirected log line by line: runs take hours and may be
                                       killed (a time limit), and block buffering lost the whole report */
  PetscCallMPI(MPI_Comm_rank(PETSC_COMM_WORLD, &rank));
  PetscCallMPI(MPI_Comm_size(PETSC_COMM_WORLD, &size));
  PetscOptionsBegin(PETSC_COMM_WORLD, NULL, "orbitcont", "");
  PetscCall(OFOptionsInt("-p", "Period of the orbits in forcing periods (>= 1)", "StrobeSetPeriods", p, &p, NULL));
  PetscCall(OFOptionsString("-o", "Output HDF5 file of the branch (rewritten after every point)", "", out, out,
                            sizeof(out), NULL));
  PetscCall(PetscOptionsBool("-o_overwrite", "Replace an existing output file", "", overwrite, &overwrite, NULL));
  PetscCall(OFOptionsString("-cont_restart", "Continue from point k of a branch file: <branch.h5>:<k>", "", restart,
                            restart, sizeof(restart), &has_restart));
  PetscCall(OFOptionsStringArray(
      "-cont_starts", "Several starts (orbit guesses, as -orbit_guess), one branch each, spread over the MPI ranks", "",
      starts, &nstarts, &has_starts));
  PetscCall(PetscOptionsBool("-quiet", "Only the report, no run header", "", quiet, &quiet, NULL));
  PetscOptionsEnd();
  if (!has_starts) nstarts = 1;
  PetscCheck(p >= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-p %" PetscInt_FMT ": the period must be an integer >= 1", p);
  PetscCheck(!has_restart || !has_starts, PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
             "-cont_restart and -cont_starts exclude each other");
  PetscCall(PetscOptionsHasHelp(NULL, &want_help));
  PetscCheck(out[0] || want_help, PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
             "-o <branch.h5> is required (the branch is written after every point)");
  for (PetscInt i = rank; i < nstarts && !want_help; i += size) {
    char path[PETSC_MAX_PATH_LEN + 16];
    PetscCall(OutputName(out, i, nstarts, path, sizeof(path)));
    PetscCall(IOCheckOutput("-o", path, overwrite)); /* before any work */
  }

  PetscCall(ProgramMapCreate(p, &central, &c->map)); /* correctors next to bifurcations (StrobeSetFDType) */
  PetscCall(StrobeGetMu(c->map.strobe, &mu));
  if (!quiet && rank == 0) {
    PetscCall(FilamentView(c->map.fil, PETSC_VIEWER_STDOUT_SELF));
    if (has_restart)
      PetscCall(
          PetscPrintf(PETSC_COMM_SELF, "  (mu above is the option's; the branch starts at the mu of %s)\n", restart));
    PetscCall(IntegratorView(c->map.in, PETSC_VIEWER_STDOUT_SELF));
    PetscCall(StrobeView(c->map.strobe, PETSC_VIEWER_STDOUT_SELF));
  }
  if (!want_help) PetscCall(IOInstallSignalHandlers()); /* the branch file stops at the point done (AppendPoint) */
  for (PetscInt i = rank; i < (want_help ? 1 : nstarts) && !IOInterrupted(); i += size) {
    Continuation cont;
    char         path[PETSC_MAX_PATH_LEN + 16];

    PetscCall(StrobeSetMu(c->map.strobe, mu)); /* the previous start's branch moved it */
    PetscCall(ContinuationCreate(c->map.strobe, &c->cont));
    cont = c->cont;
    PetscCall(ContinuationSetFromOptions(cont));
    PetscCall(ContinuationSetUp(cont));
    PetscCall(OutputName(out, i, nstarts, path, sizeof(path)));
    PetscCall(ContinuationSetOutput(cont, path));
    if (has_restart) IOCallOption("-cont_restart", ContinuationSetStartFromFile(cont, restart));
    else {
      Orbit              orbit;
      OrbitInfo          info;
      Vec                X;
      const PetscScalar *x;
      PetscCall(OrbitCreate(c->map.strobe, &c->orbit));
      orbit = c->orbit;
      PetscCall(OrbitSetFromOptions(orbit));
      if (want_help) {
        PetscCall(OrbitDestroy(&c->orbit));
        PetscCall(ContinuationDestroy(&c->cont));
        break; /* every option is registered by now */
      }
      PetscCall(OrbitSetUp(orbit));
      if (has_starts) PetscCall(OrbitSetGuessFromString(orbit, starts[i]));
      {
        SNES snes;
        KSP  ksp;
        PetscCall(OrbitGetSNES(orbit, &snes));
        PetscCall(SNESGetKSP(snes, &ksp));
        PetscCall(IOKSPStopOnSignal(ksp));
      }
      PetscCall(OrbitSolve(orbit));
      PetscCall(OrbitGetInfo(orbit, &info));
      PetscCheck(!IOInterrupted(), PETSC_COMM_SELF, PETSC_ERR_SIG,
                 "interrupted by %s in the Newton iterations of the starting orbit (start %" PetscInt_FMT
                 ", %" PetscInt_FMT " iterations): no branch point yet, %s not written",
                 IOSignalName(IOInterrupted()), i, info.newton, path);
      PetscCall(OrbitView(orbit, PETSC_VIEWER_STDOUT_SELF));
      if (!info.converged) {
        PetscCall(PetscPrintf(PETSC_COMM_SELF,
                              "orbitcont: the starting orbit (start %" PetscInt_FMT
                              ") did not converge (%s); no branch from it\n",
                              i, SNESConvergedReasons[info.reason]));
        status = 3;
        PetscCall(OrbitDestroy(&c->orbit));
        PetscCall(ContinuationDestroy(&c->cont));
        continue;
      }
      PetscCall(OrbitGetSolution(orbit, &X));
      PetscCall(VecGetArrayRead(X, &x));
      PetscCall(ContinuationSetStart(cont, x, mu));
      PetscCall(VecRestoreArrayRead(X, &x));
      PetscCall(OrbitDestroy(&c->orbit));
    }
    {
      SNES snes;
      PetscCall(ContinuationGetSNES(cont, &snes));
      PetscCall(IOSNESStopOnSignal(snes, StopContinuation, cont));
    }
    PetscCall(ContinuationRun(cont));
    PetscCall(ContinuationView(cont, PETSC_VIEWER_STDOUT_SELF));
    {
      PetscInt lost;
      PetscCall(ContinuationGetLostCount(cont, &lost));
      if (lost) status = 4;
    }
    {
      const char *written;
      PetscBool   fell;
      PetscCall(ContinuationGetOutput(cont, &written, &fell));
      if (fell && !status) status = 5;
      PetscCall(PetscPrintf(PETSC_COMM_SELF, "Wrote branch to %s\n", written));
    }
    PetscCall(ContinuationDestroy(&c->cont));
  }
  PetscCall(ProgramDestroy(c));
  PetscCall(SlepcFinalize());
  return status;
}

int main(int argc, char **argv)
{
  ProgramCtx ctx = {{NULL, NULL, NULL}, NULL, NULL, {NULL}};

  return IOProgramMain(ProgramMain, ProgramDestroy, &ctx, SlepcFinalize, argc, argv);
}

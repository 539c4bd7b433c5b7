/* orbitfind: periodic orbits of the stroboscopic map F^p by Jacobian-free Newton-Krylov, their Floquet
   multipliers (SLEPc) and a report per orbit. SNES/KSP options are unprefixed (-snes_monitor, -ksp_monitor),
   the integrator's are -integ_*, the orbit's -orbit_*, the stability solve's -stab_*. */
#include <orbit.h>
#include <stability.h>
#include <io.h>
#include <private/options.h>
#include <private/program.h>

static const char help[] = "orbitfind: periodic orbits of an elastic filament in periodically driven Stokes flow.\n"
                           "  orbitfind -p 2 -mu 0.84e6 -snes_monitor [-o orbit.h5]\n";

typedef struct {
  Orbit     orbit;
  Stability stab; /* NULL: the orbit only */
} OutputCtx;

static PetscErrorCode WriteOutput(IOFile f, void *ctx)
{
  OutputCtx *c = (OutputCtx *)ctx;

  PetscFunctionBeginUser;
  PetscCall(OrbitWrite(c->orbit, f));
  if (c->stab) PetscCall(StabilityWrite(c->stab, f));
  PetscFunctionReturn(0);
}

/* every object the program owns: ProgramDestroy destroys them at its end and, through IOProgramMain, after an
   error (each Destroy takes an object that is NULL or only partly set up) */
typedef struct {
  ProgramMap map;
  Orbit      orbit;
  Stability  stab; /* NULL: -stab 0 */
} ProgramCtx;

static PetscErrorCode ProgramDestroy(void *ctx)
{
  ProgramCtx *c = (ProgramCtx *)ctx;

  PetscFunctionBeginUser;
  PetscCall(StabilityDestroy(&c->stab));
  PetscCall(OrbitDestroy(&c->orbit));
  PetscCall(ProgramMapDestroy(&c->map));
  PetscFunctionReturn(0);
}

static int ProgramMain(int argc, char **argv, void *ctx)
{
  ProgramCtx *c    = (ProgramCtx *)ctx;
  OrbitInfo   info = {0};
  PetscInt   p = 1;
  char       out[PETSC_MAX_PATH_LEN] = "";
  PetscBool  overwrite = PETSC_FALSE, dostab = PETSC_TRUE, quiet = PETSC_FALSE;
  PetscMPIInt size;
  int         status = 0; /* 5: an output went to a fallback file */

  PetscFunctionBeginUser;
  PetscCall(SlepcInitialize(&argc, &argv, NULL, help));
  PetscCall(IOPushProgramErrorHandler("orbitfind")); /* one line for a bad option or file */
  setvbuf(stdout, NULL, _IOLBF, 0); /* a run's report reaches a redirected log line by line: runs take hours and may be
                                       killed (a time limit), and block buffering lost the whole report */
  PetscCallMPI(MPI_Comm_size(PETSC_COMM_WORLD, &size));
  PetscCheck(size == 1, PETSC_COMM_WORLD, PETSC_ERR_SUP,
             "orbitfind runs one orbit on one rank; for sweeps over parameters use one process per parameter "
             "(docs/options.md, \"MPI and GPU\")");
  PetscOptionsBegin(PETSC_COMM_WORLD, NULL, "orbitfind", "");
  PetscCall(OFOptionsInt("-p", "Period of the orbit in forcing periods (>= 1)", "StrobeSetPeriods", p, &p, NULL));
  PetscCall(OFOptionsString("-o", "Output HDF5 file for the orbit (none by default)", "", out, out, sizeof(out), NULL));
  PetscCall(PetscOptionsBool("-o_overwrite", "Replace an existing output file", "", overwrite, &overwrite, NULL));
  PetscCall(PetscOptionsBool("-stab", "Compute the Floquet multipliers of the orbit", "", dostab, &dostab, NULL));
  PetscCall(PetscOptionsBool("-quiet", "Only the report, no run header", "", quiet, &quiet, NULL));
  PetscOptionsEnd();
  PetscCheck(p >= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-p %" PetscInt_FMT ": the period must be an integer >= 1", p);
  if (out[0]) PetscCall(IOCheckOutput("-o", out, overwrite)); /* before any work: a solve can take hours */

  PetscCall(ProgramMapCreate(p, NULL, &c->map));
  if (!quiet) {
    PetscCall(FilamentView(c->map.fil, PETSC_VIEWER_STDOUT_SELF));
    PetscCall(IntegratorView(c->map.in, PETSC_VIEWER_STDOUT_SELF));
  }
  PetscCall(OrbitCreate(c->map.strobe, &c->orbit));
  PetscCall(OrbitSetFromOptions(c->orbit));
  PetscCall(OrbitSetUp(c->orbit));
  if (!quiet) PetscCall(StrobeView(c->map.strobe, PETSC_VIEWER_STDOUT_SELF));
  if (dostab) {
    PetscCall(StabilityCreate(c->map.strobe, &c->stab));
    PetscCall(StabilitySetFromOptions(c->stab));
    PetscCall(StabilitySetUp(c->stab));
  }
  {
    PetscBool help;
    PetscCall(PetscOptionsHasHelp(NULL, &help));
    if (help) goto finish; /* -help lists every option (they are all registered by now) without solving */
  }
  { /* SIGINT/SIGTERM end Newton at its next iteration (the linear solve at once), and the best iterate is written */
    SNES snes;
    KSP  ksp;
    PetscCall(IOInstallSignalHandlers());
    PetscCall(OrbitGetSNES(c->orbit, &snes));
    PetscCall(SNESGetKSP(snes, &ksp));
    PetscCall(IOKSPStopOnSignal(ksp));
  }
  PetscCall(OrbitSolve(c->orbit));
  PetscCall(OrbitGetInfo(c->orbit, &info));
  PetscCall(OrbitView(c->orbit, PETSC_VIEWER_STDOUT_SELF));
  /* the orbit is written as soon as it is found (a long stability solve cannot lose it), then again with
     /floquet once the multipliers are known; each write is temp + rename */
  for (PetscInt pass = 0; pass < 2; pass++) {
    if (pass == 1) {
      Vec x;
      if (!c->stab || !info.converged || IOInterrupted()) break;
      PetscCall(OrbitGetSolution(c->orbit, &x));
      PetscCall(StabilitySolve(c->stab, x));
      PetscCall(StabilityView(c->stab, PETSC_VIEWER_STDOUT_SELF));
    }
    if (out[0]) {
      OutputCtx octx = {c->orbit, pass == 1 ? c->stab : NULL};
      char      path[PETSC_MAX_PATH_LEN + 16], written[PETSC_MAX_PATH_LEN + 64];
      PetscBool fell;
      if (info.converged) PetscCall(PetscStrncpy(path, out, sizeof(path)));
      else PetscCall(PetscSNPrintf(path, sizeof(path), "%s.best.h5", out));
      PetscCall(IOWriteFile("-o", path, WriteOutput, &octx, written, sizeof(written), &fell));
      if (fell) status = 5;
      if (IOInterrupted() && !info.converged)
        PetscCall(PetscFPrintf(PETSC_COMM_SELF, PETSC_STDERR,
                               "orbitfind: interrupted by %s after %" PetscInt_FMT
                               " Newton iterations; best iterate written to %s\n",
                               IOSignalName(IOInterrupted()), info.newton, written));
      else
        PetscCall(PetscPrintf(PETSC_COMM_SELF, "%s %s%s\n",
                              info.converged ? "Wrote orbit to" : "Newton failed; best iterate written to", written,
                              pass == 1 ? " (with /floquet)" : ""));
    }
  }
finish:
  PetscCall(ProgramDestroy(c));
  PetscCall(SlepcFinalize());
  if (IOInterrupted()) return 128 + IOInterrupted(); /* the shell's code for a process ended by that signal */
  return info.converged || info.reason == 0 ? status : 3;
}

int main(int argc, char **argv)
{
  ProgramCtx ctx = {{NULL, NULL, NULL}, NULL, NULL};

  return IOProgramMain(ProgramMain, ProgramDestroy, &ctx, SlepcFinalize, argc, argv);
}

/* orbitsweep: dynamical phases over a (mu, sigma) grid or a list of points (paper Fig. 3), the driver of a Sweep
   (include/sweep.h): options, set-up, the run's header, the run, the exit code. */
#include <sweep.h>
#include <io.h>

static const char help[] = "orbitsweep: dynamical phases of the filament over a (mu, sigma) grid"
                           " (MPI: point i on rank i mod size).\n"
                           "  orbitsweep [model options] -sweep_mu_range lo,hi,n -sweep_sigma 0.75,1.5"
                           " -sweep_periods n -sweep_dir DIR\n"
                           "  orbitsweep [model options] -sweep_points mu1,sigma1,mu2,sigma2,..."
                           " -sweep_periods n -sweep_dir DIR\n";

/* exit code: 3 when points failed or are missing, 5 when a point file or the summary went to a fallback file */
/* the program's one object; SweepDestroy takes one that is NULL or only partly set up (IOProgramMain calls it
   after an error) */
static PetscErrorCode ProgramDestroy(void *ctx)
{
  PetscFunctionBeginUser;
  PetscCall(SweepDestroy((Sweep *)ctx));
  PetscFunctionReturn(0);
}

static int ProgramMain(int argc, char **argv, void *ctx)
{
  Sweep    *sw = (Sweep *)ctx;
  PetscBool helpflag, quiet, fell = PETSC_FALSE;
  PetscInt  nbad = 0;

  PetscFunctionBeginUser;
  PetscCall(PetscInitialize(&argc, &argv, NULL, help));
  PetscCall(IOPushProgramErrorHandler("orbitsweep")); /* one line for a bad option or file */
  /* a run's report reaches a redirected log line by line: runs take hours and may be killed (a time limit), and
     block buffering lost the whole report */
  setvbuf(stdout, NULL, _IOLBF, 0);
  PetscCall(PetscOptionsHasHelp(NULL, &helpflag));
  PetscCall(SweepCreate(PETSC_COMM_WORLD, sw));
  PetscCall(SweepSetFromOptions(*sw));
  PetscCall(SweepSetUp(*sw));
  if (!helpflag) { /* -help lists the options and runs nothing */
    PetscCall(SweepGetQuiet(*sw, &quiet));
    if (!quiet) PetscCall(SweepView(*sw, PETSC_VIEWER_STDOUT_WORLD));
    PetscCall(SweepRun(*sw));
    PetscCall(SweepGetFailedCount(*sw, &nbad));
    PetscCall(SweepGetWroteFallback(*sw, &fell));
  }
  PetscCall(ProgramDestroy(sw));
  PetscCall(PetscFinalize());
  return nbad ? 3 : (fell ? 5 : 0);
}

int main(int argc, char **argv)
{
  Sweep sw = NULL;

  return IOProgramMain(ProgramMain, ProgramDestroy, &sw, PetscFinalize, argc, argv);
}

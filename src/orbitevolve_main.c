/* orbitevolve: time evolution of the filament with stroboscopic snapshots every T/m, written to HDF5.
   Each snapshot interval is an independent integration that starts with the step -integ_dt0, so a run
   restarted from any snapshot (-init file:run.h5) reproduces the uninterrupted run bitwise. Passive tracers and a
   velocity probe (-tracers_*) ride on the integrator's step monitor only when asked for; otherwise nothing extra runs.
 */
#include <filament.h>
#include <integrator.h>
#include <io.h>
#include <tracer.h>
#include <private/options.h>

/* every object the program owns: ProgramDestroy destroys them at its end and, through IOProgramMain, after an
   error (each Destroy takes an object that is NULL or only partly set up) */
typedef struct {
  Filament   fil;
  Integrator in;
  Tracer     trc;
  IOStream   st;       /* the output, while it is written; after an error it is aborted (it keeps its last flush) */
  PetscReal *A, *B, *kappa; /* the states of a snapshot interval and the curvature (one allocation) */
} ProgramCtx;

static PetscErrorCode ProgramDestroy(void *ctx)
{
  ProgramCtx *c = (ProgramCtx *)ctx;

  PetscFunctionBeginUser;
  PetscCall(IOStreamAbort(&c->st));
  PetscCall(PetscFree3(c->A, c->B, c->kappa));
  PetscCall(TracerDestroy(&c->trc));
  PetscCall(IntegratorDestroy(&c->in));
  PetscCall(FilamentDestroy(&c->fil));
  PetscFunctionReturn(0);
}

static PetscErrorCode EvolveStreaming(ProgramCtx *, PetscBool, PetscInt, const char *, const char *, PetscInt, PetscInt,
                                      PetscReal, PetscBool, PetscBool);

static const char help[] = "orbitevolve: time evolution of an elastic filament in periodically driven Stokes flow.\n"
                           "  orbitevolve [model options] -periods n [-strobe m] -o run.h5\n";

static int ProgramMain(int argc, char **argv, void *ctx)
{
  ProgramCtx *c = (ProgramCtx *)ctx;
  Filament    fil;
  Integrator  in;
  Tracer      trc;
  PetscBool   tracers;
  PetscInt   release = -1; /* snapshot index at which the tracers are released */
  PetscInt   periods = 1, strobe = 1;
  char       out[PETSC_MAX_PATH_LEN + 64] = "", init[PETSC_MAX_PATH_LEN] = "straight";
  PetscBool  overwrite = PETSC_FALSE, progress = PETSC_TRUE, quiet = PETSC_FALSE;
  PetscReal  ckpt = 60;

  PetscFunctionBeginUser;
  PetscCall(PetscInitialize(&argc, &argv, NULL, help));
  PetscCall(IOPushProgramErrorHandler("orbitevolve")); /* one line for a bad option or file */
  setvbuf(stdout, NULL, _IOLBF, 0); /* a run's report reaches a redirected log line by line: runs take hours and may be
                                       killed (a time limit), and block buffering lost the whole report */
  PetscCall(FilamentCreate(PETSC_COMM_SELF, &c->fil));
  fil = c->fil;
  PetscCall(FilamentSetFromOptions(fil));
  PetscOptionsBegin(PETSC_COMM_WORLD, NULL, "orbitevolve", "");
  PetscCall(OFOptionsInt("-periods", "Number of forcing periods to integrate (>= 1)", "", periods, &periods, NULL));
  PetscCall(OFOptionsInt("-strobe", "Snapshots per period (>= 1); snapshot 0 is the initial state", "", strobe, &strobe,
                         NULL));
  PetscCall(OFOptionsString("-o", "Output HDF5 file", "", out, out, sizeof(out), NULL));
  PetscCall(PetscOptionsBool("-o_overwrite", "Replace an existing output file", "", overwrite, &overwrite, NULL));
  PetscCall(OFOptionsString("-init", "Initial state: straight (with -init_perturb) or file:<path.h5>[:snapshot]", "",
                            init, init, sizeof(init), NULL));
  PetscCall(PetscOptionsBool("-progress", "Progress lines on stderr (period k of n, elapsed, remaining)", "", progress,
                             &progress, NULL));
  PetscCall(OFOptionsReal(
      "-checkpoint_interval",
      "Flush the output file (the snapshots since the last flush) at most every this many wall seconds (> 0)", "", ckpt,
      &ckpt, NULL));
  PetscCall(PetscOptionsBool("-quiet", "No run header and summary on stdout", "", quiet, &quiet, NULL));
  PetscOptionsEnd();
  PetscCheck(periods >= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-periods %" PetscInt_FMT ": must be >= 1",
             periods);
  PetscCheck(strobe >= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-strobe %" PetscInt_FMT ": must be >= 1", strobe);
  PetscCheck((long long)periods * strobe < PETSC_MAX_INT, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-periods %" PetscInt_FMT " -strobe %" PetscInt_FMT ": %lld snapshots, more than the %d a run can count",
             periods, strobe, (long long)periods * strobe, (int)PETSC_MAX_INT - 1);
  PetscCheck(ckpt > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-checkpoint_interval %g: must be > 0", (double)ckpt);
  {
    PetscBool help;
    PetscCall(PetscOptionsHasHelp(NULL, &help));
    if (help) { /* -help lists the integrator's and the tracers' options too, and runs nothing */
      PetscCall(FilamentSetUp(fil));
      PetscCall(IntegratorCreate(fil, &c->in));
      PetscCall(IntegratorSetFromOptions(c->in));
      PetscCall(IntegratorSetUp(c->in));
      PetscCall(TracerCreate(fil, &c->trc));
      PetscCall(TracerSetFromOptions(c->trc));
      PetscCall(ProgramDestroy(c));
      PetscCall(PetscFinalize());
      return 0;
    }
  }
  PetscCheck(out[0], PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG, "-o: an output file name is required (e.g. -o run.h5)");
  PetscCall(IOCheckOutput("-o", out, overwrite)); /* before any work */
  PetscCall(FilamentSetUp(fil));
  PetscCall(IntegratorCreate(fil, &c->in));
  in = c->in;
  PetscCall(IntegratorSetFromOptions(in));
  PetscCall(IntegratorSetUp(in));
  PetscCall(TracerCreate(fil, &c->trc));
  trc = c->trc;
  PetscCall(TracerSetFromOptions(trc));
  PetscCall(TracerIsActive(trc, &tracers));
  if (tracers) {
    PetscInt sp;
    PetscCall(TracerGetStartPeriod(trc, &sp));
    PetscCheck(sp < periods, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
               "-tracers_start_period %" PetscInt_FMT ": must be < -periods %" PetscInt_FMT
               " (the tracers would never move)",
               sp, periods);
    release = sp * strobe;
    PetscCall(TracerAttach(trc, in));
  }
  PetscCall(IOInstallSignalHandlers()); /* a signal: flush and stop at the next snapshot */
  PetscCall(EvolveStreaming(c, tracers, release, init, out, periods, strobe, ckpt, progress, quiet));
  PetscCall(ProgramDestroy(c));
  PetscCall(PetscFinalize());
  return 0;
}

/* The tracers at the start t0 of the run: the probe's first sample, then the tracers of the -init file when it has
   them at t0 (a restart goes on with them), else their release when it is at snapshot 0. *release: the snapshot of
   the release still to come (-1: none). */
static PetscErrorCode TracersBegin(Tracer trc, const char *init, PetscReal t0, const PetscReal R0[], PetscInt *release)
{
  PetscBool restored = PETSC_FALSE;

  PetscFunctionBeginUser;
  PetscCall(TracerBegin(trc, t0, R0));
  if (!strncmp(init, "file:", 5)) {
    char path[PETSC_MAX_PATH_LEN], *colon;
    PetscCall(PetscStrncpy(path, init + 5, sizeof(path)));
    colon = strrchr(path, ':');
    if (colon) *colon = '\0';
    IOCallOption("-init", TracerLoad(trc, path, t0, &restored));
  }
  if (restored) {
    PetscCall(TracerRecord(trc, t0));
    *release = -1;
  } else if (*release == 0) {
    PetscCall(TracerRelease(trc, t0, R0));
    PetscCall(TracerRecord(trc, t0));
    *release = -1;
  }
  PetscFunctionReturn(0);
}

/* The loop of EvolveStreaming from snapshot 1; on return *R0 is the last state. With tracers (trc), each snapshot
   also records their positions from the release on; the probe samples come from the step monitor. */
static PetscErrorCode EvolveLoop(Filament fil, Integrator in, Tracer trc, PetscInt release, IOStream st,
                                 PetscInt ids[3], const char *out, PetscInt periods, PetscInt strobe, PetscReal ckpt,
                                 PetscBool progress, PetscReal t0, PetscReal **pR0, PetscReal **pR1, PetscReal *kappa,
                                 PetscInt *pnsnap, PetscLogDouble *pstart)
{
  const PetscInt  total = periods * strobe, it = ids[0], ip = ids[1], ik = ids[2];
  PetscInt        N, dim, j0, nsnap = *pnsnap;
  PetscReal       T, *R0 = *pR0, *R1 = *pR1, *sw;
  PetscLogDouble  tstart, tnow, tlast, tprog;
  IntegratorStats stats;
  PetscBool       moving = (PetscBool)(trc && release < 0); /* tracers recorded at every snapshot */

  PetscFunctionBeginUser;
  PetscCall(FilamentGetBeads(fil, &N, &dim));
  PetscCall(FilamentGetPeriod(fil, &T));
  PetscCall(PetscTime(&tstart));
  tlast = tprog = tstart;
  /* snapshot times j T/m from a global index j, so that a restart at snapshot j0 computes the same times */
  j0 = (PetscInt)PetscFloorReal(t0 * strobe / T + 0.5);
  if (j0 * T / strobe != t0) j0 = -1; /* a start off the snapshot grid: times t0 + k T/m */
  for (PetscInt k = 1; k <= total; k++) {
    const PetscReal ta = j0 >= 0 ? (j0 + k - 1) * T / strobe : t0 + (k - 1) * T / strobe;
    const PetscReal tb = j0 >= 0 ? (j0 + k) * T / strobe : t0 + k * T / strobe;
    const char     *status = NULL;
    PetscCall(IntegratorIntegrate(in, ta, tb, R0, R1));
    PetscCall(FilamentCurvature(fil, R1, kappa));
    PetscCall(IOStreamAppend(st, it, &tb));
    PetscCall(IOStreamAppend(st, ip, R1));
    PetscCall(IOStreamAppend(st, ik, kappa));
    if (trc && k == release) {
      PetscCall(TracerRelease(trc, tb, R1));
      moving = PETSC_TRUE;
    }
    if (moving) PetscCall(TracerRecord(trc, tb));
    PetscCall(IOStreamEndRecord(st)); /* a flush that a full buffer calls for falls between snapshots */
    nsnap++;
    sw = R0, R0 = R1, R1 = sw;
    PetscCall(PetscTime(&tnow));
    if (progress && tnow - tprog >= 5) { /* a line every 5 s, not one per period */
      PetscCall(PetscFPrintf(PETSC_COMM_SELF, PETSC_STDERR,
                             "orbitevolve: period %" PetscInt_FMT " of %" PetscInt_FMT
                             ", elapsed %.1f s, remaining ~%.1f s\n",
                             k / strobe, periods, tnow - tstart, (tnow - tstart) * (total - k) / k));
      tprog = tnow;
    }
    if (k == total) status = "complete";
    else if (IOInterrupted()) status = "partial (interrupted)";
    else if (tnow - tlast > ckpt) status = "partial (checkpoint)";
    if (status) {
      PetscCall(IntegratorGetStats(in, &stats));
      PetscCall(IOStreamWriteAttributeString(st, "/trajectory", "status", status));
      PetscCall(IOStreamWriteAttributeInt(st, "/trajectory", "steps", stats.steps));
      PetscCall(IOStreamWriteAttributeInt(st, "/trajectory", "rhs_evaluations", stats.rhs));
      PetscCall(IOStreamWriteAttributeReal(st, "/trajectory", "wall_time", (PetscReal)(tnow - tstart)));
      if (trc) PetscCall(TracerUpdateStream(trc));
      PetscCall(IOStreamFlush(st));
      tlast = tnow;
    }
    if (IOInterrupted() && k < total)
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_SIG, "interrupted by %s at t = %g: %s holds snapshots 0 .. %" PetscInt_FMT
              " (go on with -init file:%s)", IOSignalName(IOInterrupted()), (double)tb, out, nsnap - 1, out);
  }
  *pR0    = R0;
  *pR1    = R1;
  *pnsnap = nsnap;
  *pstart = tstart;
  PetscFunctionReturn(0);
}

/* Snapshots stream to the file (IOStream), buffered up to about 4 MiB a table and flushed at every checkpoint, so
   memory is bounded whatever -periods is and a checkpoint writes only the snapshots since the last; the tracers'
   rows and probe samples go the same way (trc, NULL without tracers). A killed run's file holds the snapshots up to
   its last flush, and -init file:<it> goes on from its last one (with its tracers). The stream and the buffers are
   c's (c->st, c->A, c->B, c->kappa): after an error ProgramDestroy aborts the stream, whose file keeps what its
   last flush wrote. */
static PetscErrorCode EvolveStreaming(ProgramCtx *c, PetscBool tracers, PetscInt release, const char *init,
                                      const char *out, PetscInt periods, PetscInt strobe, PetscReal ckpt,
                                      PetscBool progress, PetscBool quiet)
{
  Filament        fil = c->fil;
  Integrator      in  = c->in;
  Tracer          trc = tracers ? c->trc : NULL;
  PetscInt        n, N, dim, it, ip, ik, nsnap;
  PetscReal       T, t0 = 0, *R0, *R1, *kappa;
  PetscLogDouble  tstart, tnow;
  IOStream        st;
  IntegratorStats stats;
  char            desc[256];

  PetscFunctionBeginUser;
  PetscCall(FilamentGetStateSize(fil, &n));
  PetscCall(FilamentGetBeads(fil, &N, &dim));
  PetscCall(FilamentGetPeriod(fil, &T));
  PetscCall(PetscMalloc3(n, &c->A, n, &c->B, N - 2, &c->kappa));
  R0    = c->A;
  R1    = c->B;
  kappa = c->kappa;
  if (!strncmp(init, "file:", 5)) IOCallOption("-init", IOReadState(fil, init + 5, R0, &t0, NULL, 0));
  else {
    PetscCheck(!strcmp(init, "straight"), PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
               "-init %s: must be straight or file:<path.h5>[:snapshot]", init);
    PetscCall(FilamentInitialState(fil, R0));
  }
  PetscCall(IOStreamCreate("-o", out, 4 * 1048576, &c->st));
  st = c->st;
  PetscCall(IOStreamAddTable(st, "/trajectory", "time", 1, 1, &it));
  PetscCall(IOStreamAddTable(st, "/trajectory", "positions", N, dim, &ip));
  PetscCall(IOStreamAddTable(st, "/trajectory", "curvature", N - 2, 1, &ik));
  PetscCall(IOStreamWriteFilament(st, "/trajectory", fil));
  PetscCall(IOStreamWriteAttributeInt(st, "/trajectory", "periods", periods));
  PetscCall(IOStreamWriteAttributeInt(st, "/trajectory", "strobe", strobe));
  PetscCall(IntegratorGetDescription(in, desc, sizeof(desc)));
  PetscCall(IOStreamWriteAttributeString(st, "/trajectory", "integrator", desc));
  if (trc) PetscCall(TracerSetStream(trc, st));
  if (!quiet) {
    PetscCall(FilamentView(fil, PETSC_VIEWER_STDOUT_SELF));
    if (trc) PetscCall(TracerView(trc, PETSC_VIEWER_STDOUT_SELF));
    PetscCall(IntegratorView(in, PETSC_VIEWER_STDOUT_SELF));
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "Evolving %" PetscInt_FMT " periods (T = %g) from t = %g, %" PetscInt_FMT
                          " snapshots per period -> %s\n",
                          periods, (double)T, (double)t0, strobe, out));
  }
  PetscCall(FilamentCurvature(fil, R0, kappa));
  PetscCall(IOStreamAppend(st, it, &t0));
  PetscCall(IOStreamAppend(st, ip, R0));
  PetscCall(IOStreamAppend(st, ik, kappa));
  {
    PetscInt ids[3] = {it, ip, ik};
    if (trc) PetscCall(TracersBegin(trc, init, t0, R0, &release));
    PetscCall(IOStreamEndRecord(st));
    nsnap = 1;
    PetscCall(EvolveLoop(fil, in, trc, release, st, ids, out, periods, strobe, ckpt, progress, t0, &R0, &R1, kappa,
                         &nsnap, &tstart));
  }
  PetscCall(IOStreamDestroy(&c->st));
  PetscCall(PetscTime(&tnow));
  if (!quiet) {
    PetscReal strain, eb, es;
    PetscCall(IntegratorGetStats(in, &stats));
    PetscCall(FilamentBondStrain(fil, R0, &strain));
    PetscCall(FilamentEnergy(fil, R0, &eb, &es));
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "Done: %.2f s wall, %" PetscInt_FMT " steps (%" PetscInt_FMT " rejected), %" PetscInt_FMT
                          " RHS, %" PetscInt_FMT " Jacobians, %" PetscInt_FMT " linear solves\n",
                          tnow - tstart, stats.steps, stats.rejects, stats.rhs, stats.jac, stats.solves));
    {
      char line[512];
      PetscCall(IntegratorGetStepSolverSummary(in, line, sizeof(line)));
      if (line[0]) PetscCall(PetscPrintf(PETSC_COMM_SELF, "%s\n", line));
    }
    if (trc) {
      PetscInt       ts;
      PetscLogDouble sec;
      PetscCall(TracerGetCost(trc, &ts, &sec));
      PetscCall(PetscPrintf(PETSC_COMM_SELF,
                            "Tracers: %" PetscInt_FMT " RK4 steps, %.2f s wall in the tracer/probe code\n", ts, sec));
    }
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "Final state: bending energy %.6e, max bond strain %.3e; wrote %" PetscInt_FMT
                          " snapshots to %s\n",
                          (double)eb, (double)strain, nsnap, out));
  }
  PetscCall(PetscFree3(c->A, c->B, c->kappa));
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  ProgramCtx ctx = {NULL, NULL, NULL, NULL, NULL, NULL, NULL};

  return IOProgramMain(ProgramMain, ProgramDestroy, &ctx, PetscFinalize, argc, argv);
}

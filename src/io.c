/* io: HDF5 output through PetscViewerHDF5, input through the HDF5 C API. Tables are written one row per viewer time
   step, so a (rows x N x dim) dataset is rows VecView calls of a Vec with block size dim; the row count is stored
   as the attribute "rows" because the 3.18 viewer cannot report the number of time steps of a dataset. */
#if !defined(_GNU_SOURCE)
  #define _GNU_SOURCE /* memfd_create, posix_fallocate */
#endif
#include <petscvec.h>
#include <io.h>
#include <petsclayouthdf5.h>
#include <unistd.h>
#include <stdio.h>
#include <stdlib.h>
#include <errno.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <signal.h>
#include <sys/mman.h>

/* an HDF5 call of this file, checked */
#define IOCallHDF5(...) \
  do { \
    herr_t e_ = (__VA_ARGS__); \
    PetscCheck(e_ >= 0, PETSC_COMM_SELF, PETSC_ERR_LIB, "HDF5 call %s failed", #__VA_ARGS__); \
  } while (0)

/* A file is built by HDF5 in a staging copy in /dev/shm (memory) and copied to <path>.tmp.<pid> with plain write()
   calls at the commit, then renamed onto path. A failed write (disk full) is then a POSIX error that leaves
   HDF5 sound: HDF5 1.10 keeps a file whose close failed in a broken state and crashes at MPI_Finalize. Without a
   usable /dev/shm the staging copy is the temporary file itself. */
struct _p_IOFile {
  PetscViewer v;
  char        path[PETSC_MAX_PATH_LEN], tmp[PETSC_MAX_PATH_LEN + 32], stage[PETSC_MAX_PATH_LEN + 64];
};

PetscErrorCode IOFileCreate(const char *path, PetscBool overwrite, IOFile *file)
{
  static int  count = 0;
  IOFile      f;
  PetscBool   exists;
  struct stat st;
  int         fd;

  PetscFunctionBeginUser;
  PetscCheck(path && path[0], PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG, "-o: an output file name is required");
  PetscCall(PetscTestFile(path, '\0', &exists));
  PetscCheck(!exists || overwrite, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN,
             "-o %s: the file exists; pass -o_overwrite to replace it", path);
  PetscCall(PetscCalloc1(1, &f));
  PetscCall(PetscStrncpy(f->path, path, sizeof(f->path)));
  PetscCall(PetscSNPrintf(f->tmp, sizeof(f->tmp), "%s.tmp.%d", path, (int)getpid()));
  fd = open(f->tmp, O_WRONLY | O_CREAT | O_TRUNC, 0666); /* the place is taken now: a missing directory fails here */
  if (fd < 0) {
    const int e = errno;
    PetscCall(PetscFree(f));
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "cannot create %s (%s)", path, strerror(e));
  }
  (void)close(fd);
  if (stat("/dev/shm", &st) == 0 && S_ISDIR(st.st_mode) && access("/dev/shm", W_OK | X_OK) == 0)
    PetscCall(PetscSNPrintf(f->stage, sizeof(f->stage), "/dev/shm/orbitfind-%d-%d.h5", (int)getpid(), count++));
  else PetscCall(PetscStrncpy(f->stage, f->tmp, sizeof(f->stage)));
  PetscCall(PetscViewerHDF5Open(PETSC_COMM_SELF, f->stage, FILE_MODE_WRITE, &f->v));
  *file = f;
  PetscFunctionReturn(0);
}

/* Copies the staging file to the temporary one; on failure *err is errno. */
static void CopyFile(const char *from, const char *to, int *err)
{
  char    buf[1 << 16];
  int     in = open(from, O_RDONLY), out = -1;
  ssize_t n = 0;

  *err = 0;
  if (in < 0 || (out = open(to, O_WRONLY | O_TRUNC)) < 0) *err = errno;
  while (!*err && (n = read(in, buf, sizeof(buf))) > 0)
    for (ssize_t off = 0; off < n && !*err;) {
      const ssize_t w = write(out, buf + off, (size_t)(n - off));
      if (w < 0) *err = errno;
      else off += w;
    }
  if (!*err && n < 0) *err = errno;
  if (!*err && fsync(out) != 0) *err = errno;
  if (out >= 0 && close(out) != 0 && !*err) *err = errno;
  if (in >= 0) (void)close(in);
}

PetscErrorCode IOFileCommit(IOFile *file)
{
  IOFile f = *file;

  PetscFunctionBeginUser;
  PetscCall(PetscViewerDestroy(&f->v));
  if (strcmp(f->stage, f->tmp)) {
    int e;
    CopyFile(f->stage, f->tmp, &e);
    (void)remove(f->stage);
    f->stage[0] = '\0';
    PetscCheck(!e, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "cannot write %s (%s)", f->tmp, strerror(e));
  }
  PetscCheck(rename(f->tmp, f->path) == 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "cannot rename %s to %s (%s)", f->tmp,
             f->path, strerror(errno));
  PetscCall(PetscFree(f));
  *file = NULL;
  PetscFunctionReturn(0);
}

/* Also after a failed write or commit: closing a file whose writes failed may fail again, which is ignored. */
PetscErrorCode IOFileDiscard(IOFile *file)
{
  IOFile f = *file;

  PetscFunctionBeginUser;
  if (!f) PetscFunctionReturn(0);
  PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, NULL));
  (void)PetscViewerDestroy(&f->v);
  PetscCall(PetscPopErrorHandler());
  if (f->stage[0]) (void)remove(f->stage);
  (void)remove(f->tmp);
  PetscCall(PetscFree(f));
  *file = NULL;
  PetscFunctionReturn(0);
}

PetscErrorCode IOCheckOutput(const char *opt, const char *path, PetscBool overwrite)
{
  char        dir[PETSC_MAX_PATH_LEN], probe[PETSC_MAX_PATH_LEN + 32], *slash;
  struct stat st;
  int         fd;

  PetscFunctionBeginUser;
  PetscCheck(path && path[0], PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG, "%s: an output file name is required", opt);
  if (stat(path, &st) == 0) {
    PetscCheck(!S_ISDIR(st.st_mode), PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "%s %s: is a directory, not a file name",
               opt, path);
    PetscCheck(overwrite, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN,
               "%s %s: the file exists; pass -o_overwrite to replace it", opt, path);
  }
  PetscCall(PetscStrncpy(dir, path, sizeof(dir)));
  slash = strrchr(dir, '/');
  if (!slash) PetscCall(PetscStrncpy(dir, ".", sizeof(dir)));
  else if (slash == dir) dir[1] = '\0';
  else *slash = '\0';
  PetscCheck(stat(dir, &st) == 0, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "%s %s: the directory %s does not exist", opt,
             path, dir);
  PetscCheck(S_ISDIR(st.st_mode), PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "%s %s: %s is not a directory", opt, path, dir);
  /* a real file creation, under the temporary name the write will use: access() passes for root on a read-only
     mode and cannot see a read-only mount or an exhausted inode table */
  PetscCall(PetscSNPrintf(probe, sizeof(probe), "%s.tmp.%d", path, (int)getpid()));
  fd = open(probe, O_WRONLY | O_CREAT | O_EXCL, 0666);
  PetscCheck(fd >= 0, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "%s %s: cannot create files in %s (%s)", opt, path, dir,
             strerror(errno));
  (void)close(fd);
  (void)remove(probe);
  PetscFunctionReturn(0);
}

static char io_prog[64];

static PetscBool IsUserError(PetscErrorCode n)
{
  switch (n) {
  case PETSC_ERR_ARG_WRONG:
  case PETSC_ERR_ARG_OUTOFRANGE:
  case PETSC_ERR_ARG_INCOMP:
  case PETSC_ERR_ARG_SIZ:
  case PETSC_ERR_ARG_UNKNOWN_TYPE:
  case PETSC_ERR_FILE_OPEN:
  case PETSC_ERR_FILE_READ:
  case PETSC_ERR_FILE_WRITE:
  case PETSC_ERR_FILE_UNEXPECTED:
  case PETSC_ERR_USER_INPUT:
  case PETSC_ERR_USER: /* PetscOptionsEnum's unknown value of a choice option */
  case PETSC_ERR_SIG:
    return PETSC_TRUE;
  default:
    return PETSC_FALSE;
  }
}

static PetscErrorCode ProgramErrorHandler(MPI_Comm comm, int line, const char *fun, const char *file, PetscErrorCode n,
                                          PetscErrorType p, const char *mess, void *ctx)
{
  if (!IsUserError(n)) return PetscTraceBackErrorHandler(comm, line, fun, file, n, p, mess, ctx);
  if (p == PETSC_ERROR_INITIAL) {
    PetscMPIInt size = 1, rank = 0;
    (void)MPI_Comm_size(PETSC_COMM_WORLD, &size);
    (void)MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
    if (size > 1) fprintf(stderr, "[%d] %s: error: %s\n", (int)rank, io_prog, mess ? mess : "");
    else fprintf(stderr, "%s: error: %s\n", io_prog, mess ? mess : "");
    fflush(stderr);
  }
  return n;
}

/* HDF5's own error stack is silenced too: every failed HDF5 call of this code ends in a PETSc error that names the
   call or says what is wrong with the file, and the stack ("H5F__super_read(): file signature not found") only
   buried that line. */
static PetscErrorCode PopProgramErrorHandler(void)
{
  PetscFunctionBeginUser;
  PetscCall(PetscPopErrorHandler());
  PetscFunctionReturn(0);
}

PetscErrorCode IOPushProgramErrorHandler(const char *prog)
{
  PetscFunctionBeginUser;
  PetscCall(PetscStrncpy(io_prog, prog, sizeof(io_prog)));
  PetscCall(PetscPushErrorHandler(ProgramErrorHandler, NULL));
  PetscCall(PetscRegisterFinalize(PopProgramErrorHandler)); /* popped by PetscFinalize: -malloc_dump stays empty */
  IOCallHDF5(H5Eset_auto2(H5E_DEFAULT, NULL, NULL));
  PetscFunctionReturn(0);
}

PetscErrorCode IOOptionError(const char *opt, PetscErrorCode ierr)
{
  char  *spec = NULL, msg[1024];
  size_t n;

  PetscFunctionBeginUser;
  PetscCall(PetscErrorMessage(ierr, NULL, &spec));
  PetscCall(PetscStrncpy(msg, spec ? spec : "(no message)", sizeof(msg))); /* spec is PETSc's buffer, reused below */
  PetscCall(PetscStrlen(opt, &n));
  if (!strncmp(msg, opt, n) && (msg[n] == ' ' || msg[n] == ':')) SETERRQ(PETSC_COMM_SELF, ierr, "%s", msg);
  SETERRQ(PETSC_COMM_SELF, ierr, "%s: %s", opt, msg);
}

int IOProgramMain(IOProgramFn prog_main, PetscErrorCode (*destroy)(void *), void *ctx, PetscErrorCode (*fin)(void),
                  int argc, char **argv)
{
  int         rc = prog_main(argc, argv, ctx);
  PetscBool   init = PETSC_FALSE, done = PETSC_TRUE;
  PetscMPIInt size = 1;

  if (!rc) return 0;
  if (IOInterrupted()) rc = 128 + IOInterrupted(); /* the shell's code for a process ended by that signal */
  if (rc < 0 || rc > 255 || PetscInitialized(&init) || PetscFinalized(&done) || !init || done) return rc;
  (void)MPI_Comm_size(PETSC_COMM_WORLD, &size);
  if (size > 1) (void)MPI_Abort(PETSC_COMM_WORLD, rc);
  if (destroy) (void)destroy(ctx); /* an error here is reported by the handler; the exit code stays the first one */
  (void)fin();
  return rc;
}

static volatile sig_atomic_t io_signal = 0;

static void OnSignal(int sig)
{
  if (io_signal) { /* the second one: the default action, now */
    (void)signal(sig, SIG_DFL);
    (void)raise(sig);
  }
  io_signal = sig;
}

PetscErrorCode IOInstallSignalHandlers(void)
{
  struct sigaction sa;

  PetscFunctionBeginUser;
  PetscCall(PetscMemzero(&sa, sizeof(sa)));
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  PetscCheck(sigaction(SIGINT, &sa, NULL) == 0 && sigaction(SIGTERM, &sa, NULL) == 0, PETSC_COMM_SELF, PETSC_ERR_SYS,
             "sigaction: %s", strerror(errno));
  PetscFunctionReturn(0);
}

int IOInterrupted(void)
{
  return (int)io_signal;
}

const char *IOSignalName(int sig)
{
  return sig == SIGINT ? "SIGINT" : (sig == SIGTERM ? "SIGTERM" : "a signal");
}

typedef struct {
  PetscErrorCode (*test)(KSP, PetscInt, PetscReal, KSPConvergedReason *, void *);
  void *ctx;
  PetscErrorCode (*destroy)(void *);
} KSPStop;

static PetscErrorCode KSPStopTest(KSP ksp, PetscInt it, PetscReal rnorm, KSPConvergedReason *reason, void *ctx)
{
  KSPStop *s = (KSPStop *)ctx;

  PetscFunctionBeginUser;
  PetscCall(s->test(ksp, it, rnorm, reason, s->ctx));
  if (io_signal && *reason == KSP_CONVERGED_ITERATING) *reason = KSP_CONVERGED_ITS; /* Newton takes this step */
  PetscFunctionReturn(0);
}

static PetscErrorCode KSPStopDestroy(void *ctx)
{
  KSPStop *s = (KSPStop *)ctx;

  PetscFunctionBeginUser;
  if (s->destroy) PetscCall(s->destroy(s->ctx));
  PetscCall(PetscFree(s));
  PetscFunctionReturn(0);
}

/* KSPSetConvergenceTest() destroys the context of the test it replaces, so the default test gets a context of its
   own; a test with a context to destroy is left unwrapped (the signal then waits for the Newton iteration). */
PetscErrorCode IOKSPStopOnSignal(KSP ksp)
{
  KSPStop *s;
  PetscErrorCode (*test)(KSP, PetscInt, PetscReal, KSPConvergedReason *, void *);
  PetscErrorCode (*destroy)(void *);
  void *ctx;

  PetscFunctionBeginUser;
  PetscCall(KSPGetConvergenceTest(ksp, &test, &ctx, &destroy));
  if (test != KSPConvergedDefault && destroy) PetscFunctionReturn(0);
  PetscCall(PetscNew(&s));
  s->test = test;
  s->ctx  = ctx;
  if (test == KSPConvergedDefault) {
    PetscCall(KSPConvergedDefaultCreate(&s->ctx));
    s->destroy = KSPConvergedDefaultDestroy;
  }
  PetscCall(KSPSetConvergenceTest(ksp, KSPStopTest, s, KSPStopDestroy));
  PetscFunctionReturn(0);
}

typedef struct {
  IOStopFn stop;
  void    *ctx;
} SNESStop;

static PetscErrorCode SNESStopMonitor(SNES snes, PetscInt it, PetscReal fnorm, void *ctx)
{
  SNESStop *s = (SNESStop *)ctx;

  PetscFunctionBeginUser;
  if (io_signal) PetscCall(s->stop(s->ctx, (int)io_signal));
  PetscFunctionReturn(0);
}

static PetscErrorCode KSPStopMonitor(KSP ksp, PetscInt it, PetscReal rnorm, void *ctx)
{
  SNESStop *s = (SNESStop *)ctx;

  PetscFunctionBeginUser;
  if (io_signal) PetscCall(s->stop(s->ctx, (int)io_signal));
  PetscFunctionReturn(0);
}

static PetscErrorCode SNESStopDestroy(void **ctx)
{
  PetscFunctionBeginUser;
  PetscCall(PetscFree(*ctx));
  PetscFunctionReturn(0);
}

/* Monitors, not convergence tests: they add to what the solver has (its options' monitors included) and replace
   nothing. The context belongs to the SNES monitor; the KSP is the SNES's and goes with it. */
PetscErrorCode IOSNESStopOnSignal(SNES snes, IOStopFn stop, void *ctx)
{
  SNESStop *s;
  KSP       ksp;

  PetscFunctionBeginUser;
  PetscCall(PetscNew(&s));
  s->stop = stop;
  s->ctx  = ctx;
  PetscCall(SNESMonitorSet(snes, SNESStopMonitor, s, SNESStopDestroy));
  PetscCall(SNESGetKSP(snes, &ksp));
  PetscCall(KSPMonitorSet(ksp, KSPStopMonitor, s, NULL));
  PetscFunctionReturn(0);
}

/* One attempt: create, fill, commit; on failure the temporary file is removed and msg[] says why. */
static PetscErrorCode TryWrite(const char *path, IOWriteFn fn, void *ctx, PetscErrorCode *err, char msg[], size_t len)
{
  IOFile         f = NULL;
  PetscErrorCode ierr;
  H5E_auto2_t    efunc;
  void          *edata;

  PetscFunctionBeginUser;
  msg[0] = '\0';
  IOCallHDF5(H5Eget_auto2(H5E_DEFAULT, &efunc, &edata));
  IOCallHDF5(H5Eset_auto2(H5E_DEFAULT, NULL, NULL)); /* the message below says what failed */
  PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, NULL));
  ierr = IOFileCreate(path, PETSC_TRUE, &f);
  if (!ierr) ierr = fn(f, ctx);
  if (!ierr) ierr = IOFileCommit(&f);
  PetscCall(PetscPopErrorHandler());
  if (ierr) {
    char *spec = NULL;
    PetscCall(PetscErrorMessage(ierr, NULL, &spec));
    PetscCall(PetscStrncpy(msg, spec ? spec : "write failed", len));
    PetscCall(IOFileDiscard(&f));
  }
  IOCallHDF5(H5Eset_auto2(H5E_DEFAULT, efunc, edata));
  *err = ierr;
  PetscFunctionReturn(0);
}

PetscErrorCode IOWriteFile(const char *opt, const char *path, IOWriteFn fn, void *ctx, char written[], size_t len,
                           PetscBool *fellback)
{
  PetscErrorCode ierr;
  char           why[1024], why2[1024], alt[PETSC_MAX_PATH_LEN + 64], tried[3 * PETSC_MAX_PATH_LEN] = "";
  const char    *base = strrchr(path, '/'), *tmpdir = getenv("TMPDIR");
  const char    *dirs[2];

  PetscFunctionBeginUser;
  *fellback = PETSC_FALSE;
  PetscCall(TryWrite(path, fn, ctx, &ierr, why, sizeof(why)));
  if (!ierr) {
    if (written) PetscCall(PetscStrncpy(written, path, len));
    PetscFunctionReturn(0);
  }
  base    = base ? base + 1 : path;
  dirs[0] = ".";
  dirs[1] = tmpdir && tmpdir[0] ? tmpdir : "/tmp";
  for (PetscInt d = 0; d < 2; d++) {
    PetscCall(PetscSNPrintf(alt, sizeof(alt), "%s/%s.fallback-%d.h5", dirs[d], base, (int)getpid()));
    PetscCall(TryWrite(alt, fn, ctx, &ierr, why2, sizeof(why2)));
    if (!ierr) {
      PetscCall(PetscFPrintf(PETSC_COMM_SELF, PETSC_STDERR,
                             "%s %s: writing failed (%s); the result was written to %s instead\n", opt, path, why,
                             alt));
      if (written) PetscCall(PetscStrncpy(written, alt, len));
      *fellback = PETSC_TRUE;
      PetscFunctionReturn(0);
    }
    PetscCall(PetscStrlcat(tried, d ? ", " : "", sizeof(tried)));
    PetscCall(PetscStrlcat(tried, alt, sizeof(tried)));
  }
  SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE,
          "%s %s: writing failed (%s), and so did the fallback files %s (%s): the result is lost", opt, path, why,
          tried, why2);
}

PetscErrorCode IOWriteTable(IOFile f, const char *group, const char *name, PetscInt rows, PetscInt cols, PetscInt bs,
                            const PetscReal data[])
{
  Vec  row;
  char obj[PETSC_MAX_PATH_LEN];

  PetscFunctionBeginUser;
  for (PetscInt k = 0; k < rows * cols * bs; k++)
    PetscCheck(!PetscIsInfOrNanReal(data[k]), PETSC_COMM_SELF, PETSC_ERR_FP,
               "refusing to write non-finite values to %s/%s (row %" PetscInt_FMT ")", group, name, k / (cols * bs));
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, cols * bs, &row));
  PetscCall(VecSetBlockSize(row, bs));
  PetscCall(PetscObjectSetName((PetscObject)row, name));
  PetscCall(PetscViewerHDF5PushGroup(f->v, group));
  PetscCall(PetscViewerHDF5PushTimestepping(f->v));
  for (PetscInt k = 0; k < rows; k++) {
    PetscScalar *a;
    PetscCall(VecGetArrayWrite(row, &a));
    PetscCall(PetscArraycpy(a, &data[k * cols * bs], cols * bs));
    PetscCall(VecRestoreArrayWrite(row, &a));
    PetscCall(PetscViewerHDF5SetTimestep(f->v, k));
    PetscCall(VecView(row, f->v));
  }
  PetscCall(PetscViewerHDF5PopTimestepping(f->v));
  PetscCall(PetscViewerHDF5PopGroup(f->v));
  PetscCall(VecDestroy(&row));
  PetscCall(PetscSNPrintf(obj, sizeof(obj), "%s/%s", group, name));
  PetscCall(PetscViewerHDF5WriteAttribute(f->v, obj, "rows", PETSC_INT, &rows));
  PetscFunctionReturn(0);
}

PetscErrorCode IOWriteAttributeReal(IOFile f, const char *obj, const char *name, PetscReal x)
{
  PetscFunctionBeginUser;
  PetscCall(PetscViewerHDF5WriteAttribute(f->v, obj, name, PETSC_REAL, &x));
  PetscFunctionReturn(0);
}

PetscErrorCode IOWriteAttributeInt(IOFile f, const char *obj, const char *name, PetscInt x)
{
  PetscFunctionBeginUser;
  PetscCall(PetscViewerHDF5WriteAttribute(f->v, obj, name, PETSC_INT, &x));
  PetscFunctionReturn(0);
}

PetscErrorCode IOWriteAttributeString(IOFile f, const char *obj, const char *name, const char *s)
{
  PetscFunctionBeginUser;
  PetscCall(PetscViewerHDF5WriteAttribute(f->v, obj, name, PETSC_STRING, s));
  PetscFunctionReturn(0);
}

/* The filament's attributes (N, dim, mu, sigma, K, d_over_a, init_angle_degrees, period, flow, hydro, units), one
   list for the two writers: a file's (IOWriteFilament) and a stream's (IOStreamWriteFilament) */
typedef struct {
  PetscErrorCode (*wint)(void *, const char *, const char *, PetscInt);
  PetscErrorCode (*wreal)(void *, const char *, const char *, PetscReal);
  PetscErrorCode (*wstr)(void *, const char *, const char *, const char *);
  void *ctx;
} AttributeWriter;

static PetscErrorCode WriteFilamentAttributes(const AttributeWriter *w, const char *group, Filament fil)
{
  PetscInt      N, dim;
  PetscReal     mu, sigma, K, d_over_a, angle;
  FilamentFlow  flow;
  FilamentHydro hydro;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetBeads(fil, &N, &dim));
  PetscCall(FilamentGetParameters(fil, &mu, &sigma, &K, &d_over_a));
  PetscCall(FilamentGetInitAngle(fil, &angle));
  PetscCall(FilamentGetFlow(fil, &flow));
  PetscCall(FilamentGetHydro(fil, &hydro));
  PetscCall(w->wint(w->ctx, group, "N", N));
  PetscCall(w->wint(w->ctx, group, "dim", dim));
  PetscCall(w->wreal(w->ctx, group, "mu", mu));
  PetscCall(w->wreal(w->ctx, group, "sigma", sigma));
  PetscCall(w->wreal(w->ctx, group, "K", K));
  PetscCall(w->wreal(w->ctx, group, "d_over_a", d_over_a));
  PetscCall(w->wreal(w->ctx, group, "init_angle_degrees", angle * 180 / PETSC_PI));
  PetscCall(w->wreal(w->ctx, group, "period", 2 * PETSC_PI / sigma));
  PetscCall(w->wstr(w->ctx, group, "flow", FilamentFlows[flow]));
  PetscCall(w->wstr(w->ctx, group, "hydro", FilamentHydros[hydro]));
  PetscCall(w->wstr(w->ctx, group, "units", "L = 1, time 1/S, 8 pi eta = 1"));
  PetscFunctionReturn(0);
}

static PetscErrorCode FileInt(void *c, const char *g, const char *n, PetscInt x)
{
  return IOWriteAttributeInt((IOFile)c, g, n, x);
}
static PetscErrorCode FileReal(void *c, const char *g, const char *n, PetscReal x)
{
  return IOWriteAttributeReal((IOFile)c, g, n, x);
}
static PetscErrorCode FileString(void *c, const char *g, const char *n, const char *x)
{
  return IOWriteAttributeString((IOFile)c, g, n, x);
}

PetscErrorCode IOWriteFilament(IOFile f, const char *group, Filament fil)
{
  const AttributeWriter w = {FileInt, FileReal, FileString, f};

  PetscFunctionBeginUser;
  PetscCall(WriteFilamentAttributes(&w, group, fil));
  PetscFunctionReturn(0);
}

#define IO_STREAM_MAX      8
#define IO_STREAM_MAX_ATTR 64

typedef struct {
  hid_t      d;
  PetscInt   cols, bs, done, nbuf, chunk; /* done: rows in the file; chunk: rows per chunk */
  PetscInt   cap, alloc, mark;             /* rows: at most buffered, allocated, buffered at the last record's end */
  PetscReal *buf;
  char       obj[PETSC_MAX_PATH_LEN], group[PETSC_MAX_PATH_LEN], name[64];
} StreamTable;

/* an attribute set on the stream, written at the next flush: between flushes HDF5 holds no unwritten change, so a
   flush that cannot start (no space) leaves nothing that closing the file would still have to write */
typedef struct {
  char      obj[PETSC_MAX_PATH_LEN], name[64];
  hid_t     type; /* H5T_NATIVE_INT, H5T_NATIVE_DOUBLE, or -1 for a string */
  int       i;
  double    r;
  char     *s;
  PetscBool dirty;
} StreamAttribute;

struct _p_IOStream {
  hid_t           f;
  PetscInt        ntab, nattr;
  size_t          bytes; /* buffer of each table */
  PetscBool       visible; /* renamed onto path */
  PetscBool       broken;  /* a flush failed: HDF5 may hold changes that must not reach the file */
  PetscBool       fallback; /* the fallback file of a failed flush: no fallback of its own */
  StreamTable     tab[IO_STREAM_MAX];
  StreamAttribute attr[IO_STREAM_MAX_ATTR];
  char            opt[32], path[PETSC_MAX_PATH_LEN], tmp[PETSC_MAX_PATH_LEN + 32];
};

PetscErrorCode IOStreamCreate(const char *opt, const char *path, size_t bytes, IOStream *stream)
{
  IOStream s;

  PetscFunctionBeginUser;
  /* past a file size limit (ulimit -f) a write fails with EFBIG, which the flush reports, instead of the signal's
     default action that ends the process without a word */
  (void)signal(SIGXFSZ, SIG_IGN);
  PetscCall(PetscNew(&s));
  s->bytes = bytes;
  PetscCall(PetscStrncpy(s->opt, opt, sizeof(s->opt)));
  PetscCall(PetscStrncpy(s->path, path, sizeof(s->path)));
  PetscCall(PetscSNPrintf(s->tmp, sizeof(s->tmp), "%s.tmp.%d", path, (int)getpid()));
  s->f = H5Fcreate(s->tmp, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (s->f < 0) {
    const int e = errno;
    char      tmp[sizeof(s->tmp)];
    PetscCall(PetscStrncpy(tmp, s->tmp, sizeof(tmp)));
    PetscCall(PetscFree(s));
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "%s %s: cannot create %s (%s)", opt, path, tmp, strerror(e));
  }
  *stream = s;
  PetscFunctionReturn(0);
}

static PetscErrorCode StreamGroup(IOStream s, const char *group)
{
  PetscFunctionBeginUser;
  if (H5Lexists(s->f, group, H5P_DEFAULT) <= 0) {
    hid_t g = H5Gcreate2(s->f, group, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    PetscCheck(g >= 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "%s: cannot create the group %s", s->path, group);
    IOCallHDF5(H5Gclose(g));
  }
  PetscFunctionReturn(0);
}

static PetscErrorCode StreamAttr(IOStream s, const char *obj, const char *name, hid_t type, const void *x)
{
  hid_t sp, a;

  PetscFunctionBeginUser;
  if (H5Aexists_by_name(s->f, obj, name, H5P_DEFAULT) > 0) IOCallHDF5(H5Adelete_by_name(s->f, obj, name, H5P_DEFAULT));
  sp = H5Screate(H5S_SCALAR);
  a  = H5Acreate_by_name(s->f, obj, name, type, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  PetscCheck(a >= 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "%s: cannot write the attribute %s of %s", s->path, name,
             obj);
  IOCallHDF5(H5Awrite(a, type, x));
  IOCallHDF5(H5Aclose(a));
  IOCallHDF5(H5Sclose(sp));
  PetscFunctionReturn(0);
}

/* the pending entry of attribute obj:name (a new one, or the one set before) */
static PetscErrorCode StreamAttrEntry(IOStream s, const char *obj, const char *name, hid_t type, StreamAttribute **e)
{
  PetscFunctionBeginUser;
  *e = NULL;
  for (PetscInt i = 0; i < s->nattr && !*e; i++)
    if (!strcmp(s->attr[i].obj, obj) && !strcmp(s->attr[i].name, name)) *e = &s->attr[i];
  if (!*e) {
    PetscCheck(s->nattr < IO_STREAM_MAX_ATTR, PETSC_COMM_SELF, PETSC_ERR_SUP, "at most %d attributes in a stream",
               IO_STREAM_MAX_ATTR);
    *e = &s->attr[s->nattr++];
    PetscCall(PetscStrncpy((*e)->obj, obj, sizeof((*e)->obj)));
    PetscCall(PetscStrncpy((*e)->name, name, sizeof((*e)->name)));
  }
  PetscCall(PetscFree((*e)->s));
  (*e)->type  = type;
  (*e)->dirty = PETSC_TRUE;
  PetscFunctionReturn(0);
}

PetscErrorCode IOStreamWriteAttributeReal(IOStream s, const char *obj, const char *name, PetscReal x)
{
  StreamAttribute *e;

  PetscFunctionBeginUser;
  PetscCall(StreamAttrEntry(s, obj, name, H5T_NATIVE_DOUBLE, &e));
  e->r = (double)x;
  PetscFunctionReturn(0);
}

PetscErrorCode IOStreamWriteAttributeInt(IOStream s, const char *obj, const char *name, PetscInt x)
{
  StreamAttribute *e;

  PetscFunctionBeginUser;
  PetscCall(StreamAttrEntry(s, obj, name, H5T_NATIVE_INT, &e));
  e->i = (int)x;
  PetscFunctionReturn(0);
}

PetscErrorCode IOStreamWriteAttributeString(IOStream s, const char *obj, const char *name, const char *str)
{
  StreamAttribute *e;

  PetscFunctionBeginUser;
  PetscCall(StreamAttrEntry(s, obj, name, -1, &e));
  PetscCall(PetscStrallocpy(str, &e->s));
  PetscFunctionReturn(0);
}

static PetscErrorCode StreamWriteAttributes(IOStream s)
{
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < s->nattr; i++) {
    StreamAttribute *e = &s->attr[i];
    if (!e->dirty) continue;
    PetscCall(StreamGroup(s, e->obj));
    if (e->type == -1) {
      hid_t t = H5Tcopy(H5T_C_S1);
      IOCallHDF5(H5Tset_size(t, strlen(e->s) + 1));
      IOCallHDF5(H5Tset_strpad(t, H5T_STR_NULLTERM));
      PetscCall(StreamAttr(s, e->obj, e->name, t, e->s));
      IOCallHDF5(H5Tclose(t));
    } else
      PetscCall(StreamAttr(s, e->obj, e->name, e->type,
                           e->type == H5T_NATIVE_INT ? (const void *)&e->i : (const void *)&e->r));
    e->dirty = PETSC_FALSE;
  }
  PetscFunctionReturn(0);
}

static PetscErrorCode StreamInt(void *c, const char *g, const char *n, PetscInt x)
{
  return IOStreamWriteAttributeInt((IOStream)c, g, n, x);
}
static PetscErrorCode StreamReal(void *c, const char *g, const char *n, PetscReal x)
{
  return IOStreamWriteAttributeReal((IOStream)c, g, n, x);
}
static PetscErrorCode StreamString(void *c, const char *g, const char *n, const char *x)
{
  return IOStreamWriteAttributeString((IOStream)c, g, n, x);
}

PetscErrorCode IOStreamWriteFilament(IOStream s, const char *group, Filament fil)
{
  const AttributeWriter w = {StreamInt, StreamReal, StreamString, s};

  PetscFunctionBeginUser;
  PetscCall(WriteFilamentAttributes(&w, group, fil));
  PetscFunctionReturn(0);
}

/* A dataset rows x cols [x bs] with unlimited rows, in chunks of about 64 KiB (the viewer's one-row chunks made
   the 200 001 snapshots of a run 200 001 chunks), with the attributes of IOWriteTable's. */
PetscErrorCode IOStreamAddTable(IOStream s, const char *group, const char *name, PetscInt cols, PetscInt bs,
                                PetscInt *id)
{
  StreamTable  *t;
  const int     nd      = bs > 1 ? 3 : 2;
  const hsize_t rowsize = (hsize_t)(cols * bs) * sizeof(PetscReal);
  hsize_t dims[3] = {0, (hsize_t)cols, (hsize_t)bs}, maxd[3] = {H5S_UNLIMITED, (hsize_t)cols, (hsize_t)bs}, chunk[3];
  hid_t         sp, pl;
  int           one = 1, zero = 0;

  PetscFunctionBeginUser;
  PetscCheck(s->ntab < IO_STREAM_MAX, PETSC_COMM_SELF, PETSC_ERR_SUP, "at most %d tables in a stream", IO_STREAM_MAX);
  t = &s->tab[s->ntab];
  PetscCall(StreamGroup(s, group));
  PetscCall(PetscSNPrintf(t->obj, sizeof(t->obj), "%s/%s", group, name));
  PetscCall(PetscStrncpy(t->group, group, sizeof(t->group)));
  PetscCall(PetscStrncpy(t->name, name, sizeof(t->name)));
  chunk[0] = PetscMax(1, 65536 / rowsize);
  chunk[1] = dims[1];
  chunk[2] = dims[2];
  sp       = H5Screate_simple(nd, dims, maxd);
  pl       = H5Pcreate(H5P_DATASET_CREATE);
  IOCallHDF5(H5Pset_chunk(pl, nd, chunk));
  t->d = H5Dcreate2(s->f, t->obj, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, pl, H5P_DEFAULT);
  IOCallHDF5(H5Pclose(pl));
  IOCallHDF5(H5Sclose(sp));
  PetscCheck(t->d >= 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "%s: cannot create the dataset %s", s->path, t->obj);
  PetscCall(StreamAttr(s, t->obj, "timestepping", H5T_NATIVE_INT, &one));
  PetscCall(StreamAttr(s, t->obj, "rows", H5T_NATIVE_INT, &zero));
  t->cols  = cols;
  t->bs    = bs;
  t->chunk = (PetscInt)chunk[0];
  t->cap   = (PetscInt)PetscMax(1, s->bytes / rowsize);
  *id = s->ntab++;
  PetscFunctionReturn(0);
}

PetscErrorCode IOStreamAppend(IOStream s, PetscInt id, const PetscReal row[])
{
  StreamTable *t = &s->tab[id];

  PetscFunctionBeginUser;
  if (t->nbuf == t->cap) PetscCall(IOStreamFlush(s)); /* a record larger than the buffer: flushed within it */
  if (t->nbuf == t->alloc) { /* the buffer grows to its cap as rows come: a short run holds only what it has */
    PetscReal     *b;
    const PetscInt alloc = PetscMin(t->cap, PetscMax(2 * t->alloc, 64));
    PetscCall(PetscMalloc1(alloc * t->cols * t->bs, &b));
    PetscCall(PetscArraycpy(b, t->buf, t->nbuf * t->cols * t->bs));
    PetscCall(PetscFree(t->buf));
    t->buf   = b;
    t->alloc = alloc;
  }
  for (PetscInt k = 0; k < t->cols * t->bs; k++)
    PetscCheck(!PetscIsInfOrNanReal(row[k]), PETSC_COMM_SELF, PETSC_ERR_FP,
               "refusing to write non-finite values to %s (row %" PetscInt_FMT ")", t->obj, t->done + t->nbuf);
  PetscCall(PetscArraycpy(&t->buf[t->nbuf * t->cols * t->bs], row, t->cols * t->bs));
  t->nbuf++;
  PetscFunctionReturn(0);
}

PetscErrorCode IOStreamPending(IOStream s, PetscInt *rows)
{
  PetscFunctionBeginUser;
  *rows = 0;
  for (PetscInt i = 0; i < s->ntab; i++) *rows = PetscMax(*rows, s->tab[i].nbuf);
  PetscFunctionReturn(0);
}

PetscErrorCode IOStreamEndRecord(IOStream s)
{
  PetscBool full = PETSC_FALSE;

  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < s->ntab; i++) {
    StreamTable *t = &s->tab[i];
    if (t->nbuf + (t->nbuf - t->mark) > t->cap) full = PETSC_TRUE; /* another record of this size would not fit */
  }
  if (full) PetscCall(IOStreamFlush(s));
  for (PetscInt i = 0; i < s->ntab; i++) s->tab[i].mark = s->tab[i].nbuf;
  PetscFunctionReturn(0);
}

/* Bytes the next flush may add to the file: the new chunks of every table, the B-tree nodes that index them and the
   object headers of the attributes (a sixteenth of the data and 64 KiB cover them with room: a flush of 8 MiB adds
   about 40 KiB of metadata), and the attributes' values. */
static hsize_t StreamFlushBytes(IOStream s)
{
  hsize_t raw = 0, meta = 65536;

  for (PetscInt i = 0; i < s->ntab; i++) {
    const StreamTable *t = &s->tab[i];
    const hsize_t      had  = (hsize_t)((t->done + t->chunk - 1) / t->chunk);
    const hsize_t      will = (hsize_t)((t->done + t->nbuf + t->chunk - 1) / t->chunk);
    raw += (will - had) * (hsize_t)(t->chunk * t->cols * t->bs) * sizeof(PetscReal);
  }
  for (PetscInt i = 0; i < s->nattr; i++)
    if (s->attr[i].dirty) meta += 512 + (s->attr[i].s ? strlen(s->attr[i].s) : 0);
  return raw + raw / 16 + meta;
}

/* The file's descriptor (sec2, HDF5's default driver), or -1 for another driver. */
static int StreamDescriptor(IOStream s)
{
  hid_t fapl = H5Fget_access_plist(s->f);
  int  *fd   = NULL;

  if (fapl < 0) return -1;
  if (H5Pget_driver(fapl) != H5FD_SEC2 || H5Fget_vfd_handle(s->f, fapl, (void **)&fd) < 0 || !fd) fd = NULL;
  (void)H5Pclose(fapl);
  return fd ? *fd : -1;
}

/* Writes the rows buffered in s to a new stream file alt: the same tables holding only those rows, each with the
   attribute first_row (the index of its first row in s's file), and every attribute set on s. The buffers are lent to
   the copy, not copied. On failure alt and its temporary are removed and why[] says what failed. */
static PetscErrorCode StreamWriteCopy(IOStream s, const char *alt, PetscErrorCode *err, char why[], size_t len)
{
  IOStream       c = NULL;
  PetscErrorCode ierr;

  PetscFunctionBeginUser;
  why[0] = '\0';
  PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, NULL));
  ierr = IOStreamCreate(s->opt, alt, s->bytes, &c);
  if (!ierr) c->fallback = PETSC_TRUE;
  for (PetscInt i = 0; !ierr && i < s->ntab; i++) {
    PetscInt id;
    ierr = IOStreamAddTable(c, s->tab[i].group, s->tab[i].name, s->tab[i].cols, s->tab[i].bs, &id);
    if (!ierr) ierr = IOStreamWriteAttributeInt(c, s->tab[i].obj, "first_row", s->tab[i].done);
  }
  for (PetscInt i = 0; !ierr && i < s->nattr; i++) {
    const StreamAttribute *e = &s->attr[i];
    if (e->type == -1) ierr = IOStreamWriteAttributeString(c, e->obj, e->name, e->s);
    else if (e->type == H5T_NATIVE_INT) ierr = IOStreamWriteAttributeInt(c, e->obj, e->name, e->i);
    else ierr = IOStreamWriteAttributeReal(c, e->obj, e->name, e->r);
  }
  if (!ierr) {
    for (PetscInt i = 0; i < s->ntab; i++) {
      c->tab[i].buf   = s->tab[i].buf;
      c->tab[i].nbuf  = s->tab[i].nbuf;
      c->tab[i].alloc = s->tab[i].alloc;
    }
    ierr = IOStreamFlush(c);
    for (PetscInt i = 0; i < s->ntab; i++) { /* the buffers go back to s */
      c->tab[i].buf   = NULL;
      c->tab[i].nbuf  = 0;
      c->tab[i].alloc = 0;
    }
  }
  if (!ierr) ierr = IOStreamDestroy(&c);
  PetscCall(PetscPopErrorHandler());
  if (ierr) {
    char *spec = NULL;
    PetscCall(PetscErrorMessage(ierr, NULL, &spec));
    PetscCall(PetscStrncpy(why, spec && spec[0] ? spec : "write failed", len));
    if (c) PetscCall(IOStreamAbort(&c));
  }
  *err = ierr;
  PetscFunctionReturn(0);
}

/* After a failed flush of s: the rows it holds go to a fallback file, <name>.fallback-<pid>.h5 in the working
   directory, else in $TMPDIR or /tmp (as IOWriteFile's results do). msg[] gets the end of the flush's error message:
   the file that took them, or the files tried and why they failed. */
static PetscErrorCode StreamFallback(IOStream s, char msg[], size_t len)
{
  const char    *base = strrchr(s->path, '/'), *tmpdir = getenv("TMPDIR");
  const char    *dirs[2];
  const PetscInt next = s->ntab ? s->tab[0].nbuf : 0, first = s->ntab ? s->tab[0].done : 0;
  char           alt[PETSC_MAX_PATH_LEN + 64], why[1024], tried[3 * PETSC_MAX_PATH_LEN] = "";
  PetscErrorCode ierr = 0;

  PetscFunctionBeginUser;
  msg[0] = '\0';
  if (s->fallback) PetscFunctionReturn(0);
  base    = base ? base + 1 : s->path;
  dirs[0] = ".";
  dirs[1] = tmpdir && tmpdir[0] ? tmpdir : "/tmp";
  for (PetscInt d = 0; d < 2; d++) {
    PetscCall(PetscSNPrintf(alt, sizeof(alt), "%s/%s.fallback-%d.h5", dirs[d], base, (int)getpid()));
    PetscCall(StreamWriteCopy(s, alt, &ierr, why, sizeof(why)));
    if (!ierr) {
      PetscCall(PetscSNPrintf(msg, len,
                              "; these %" PetscInt_FMT " snapshots (rows %" PetscInt_FMT " .. %" PetscInt_FMT
                              " of the run) were written to %s instead", next, first, first + next - 1, alt));
      PetscFunctionReturn(0);
    }
    PetscCall(PetscStrlcat(tried, d ? ", " : "", sizeof(tried)));
    PetscCall(PetscStrlcat(tried, alt, sizeof(tried)));
  }
  PetscCall(PetscSNPrintf(msg, len,
                          "; the fallback files %s failed too (%s): these %" PetscInt_FMT " snapshots are lost", tried,
                          why, next));
  PetscFunctionReturn(0);
}

/* HDF5 updates its file in place, so a write that fails halfway (disk full) leaves metadata that no longer matches
   the data, and the whole file unreadable. The flush therefore first reserves the disk blocks it may use
   (posix_fallocate past the file's end, StreamFlushBytes): when the disk or a size limit cannot take them, the flush
   stops before HDF5 writes anything and the file stays as its last flush left it. The reserved space past HDF5's end
   is given back by the next flush (HDF5 cuts the file to its end) or at IOStreamDestroy. Writes into reserved blocks
   do not fail for space on file systems that update in place (ext4, xfs, tmpfs); copy-on-write ones (btrfs, zfs)
   may still fail there, and so may a device error: then the file may be damaged, and the message says so. */
PetscErrorCode IOStreamFlush(IOStream s)
{
  const PetscInt kept = s->ntab ? s->tab[0].done : 0;
  hsize_t        size = 0, need = StreamFlushBytes(s);
  PetscErrorCode ierr = 0;
  int            fd   = StreamDescriptor(s), e;
  PetscLogDouble t0, t1;

  PetscFunctionBeginUser;
  PetscCall(PetscTime(&t0));
  PetscCheck(!s->broken, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "%s %s: the stream stopped at an earlier write error",
             s->opt, s->path);
  /* a fallback file reserves too: a write that fails inside HDF5 leaves it dirty data that its close then tries to
     write, which under a file size limit fails again and leaves the file open in HDF5 to the end of the process */
  e = fd >= 0 && H5Fget_filesize(s->f, &size) >= 0 ? posix_fallocate(fd, (off_t)size, (off_t)need) : 0;
  if (e == ENOSPC || e == EFBIG || e == EDQUOT || e == EIO) { /* others (no support for it): the flush goes on */
    const PetscInt next = s->ntab ? s->tab[0].nbuf : 0;
    char           fb[4 * PETSC_MAX_PATH_LEN + 1024];
    s->broken = PETSC_TRUE; /* HDF5 has nothing to write yet: closing leaves the file as it is */
    /* in a fallback file the message is only the cause: StreamFallback's message gives the rest */
    PetscCheck(!s->fallback, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "%s", strerror(e));
    PetscCall(StreamFallback(s, fb, sizeof(fb)));
    PetscCheck(!s->visible, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE,
               "%s %s: cannot write the next %" PetscInt_FMT
               " snapshots (%s): the run stops; the file keeps the %" PetscInt_FMT
               " snapshots flushed before, intact%s",
               s->opt, s->path, next, strerror(e), kept, fb);
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE,
            "%s %s: cannot write the first %" PetscInt_FMT " snapshots (%s): the run stops, and no file is left%s",
            s->opt, s->path, next, strerror(e), fb);
  }
  PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, NULL)); /* one message below, whichever call failed */
  ierr = StreamWriteAttributes(s);
  for (PetscInt i = 0; !ierr && i < s->ntab; i++) {
    StreamTable  *t        = &s->tab[i];
    const hsize_t n        = (hsize_t)(t->nbuf * t->cols * t->bs);
    hsize_t       dims[3]  = {(hsize_t)(t->done + t->nbuf), (hsize_t)t->cols, (hsize_t)t->bs};
    hsize_t       start[3] = {(hsize_t)t->done, 0, 0}, cnt[3] = {(hsize_t)t->nbuf, (hsize_t)t->cols, (hsize_t)t->bs};
    hid_t         fs, ms;
    herr_t        w;
    int           rows;

    if (!t->nbuf) continue;
    w  = H5Dset_extent(t->d, dims);
    fs = H5Dget_space(t->d);
    if (w >= 0) w = H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, cnt, NULL);
    ms = H5Screate_simple(1, &n, NULL);
    if (w >= 0) w = H5Dwrite(t->d, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, t->buf);
    (void)H5Sclose(ms);
    (void)H5Sclose(fs);
    if (w < 0) {
      ierr = PETSC_ERR_FILE_WRITE;
      break;
    }
    rows = (int)(t->done + t->nbuf);
    ierr = StreamAttr(s, t->obj, "rows", H5T_NATIVE_INT, &rows);
  }
  e = errno;
  if (!ierr && H5Fflush(s->f, H5F_SCOPE_GLOBAL) < 0) ierr = PETSC_ERR_FILE_WRITE, e = errno;
  PetscCall(PetscPopErrorHandler());
  if (ierr) {
    char fb[4 * PETSC_MAX_PATH_LEN + 1024];
    s->broken = PETSC_TRUE;
    /* in a fallback file the message is only the cause: StreamFallback's message gives the rest */
    PetscCheck(!s->fallback, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "%s", strerror(e));
    PetscCall(StreamFallback(s, fb, sizeof(fb)));
    PetscCheck(
        !s->visible, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE,
        "%s %s: writing failed (%s) after the space for it was reserved: the run stops; the file had %" PetscInt_FMT
        " snapshots at its last flush and may now be damaged%s",
        s->opt, s->path, strerror(e), kept, fb);
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "%s %s: writing failed (%s): the run stops, and no file is left%s",
            s->opt, s->path, strerror(e), fb);
  }
  for (PetscInt i = 0; i < s->ntab; i++) {
    s->tab[i].done += s->tab[i].nbuf;
    s->tab[i].nbuf = s->tab[i].mark = 0;
  }
  if (fd >= 0) {
    hsize_t after = 0;
    (void)H5Fget_filesize(s->f, &after);
    PetscCall(PetscTime(&t1)); /* the write's cost, which tests/stream_scale_check.sh bounds */
    PetscCall(PetscInfo(NULL,
                        "stream %s: flushed %" PetscInt_FMT
                        " snapshots in %.6f s, the file grew by %llu bytes of the %llu"
                        " reserved\n",
                        s->path, s->ntab ? s->tab[0].done - kept : 0, (double)(t1 - t0),
                        (unsigned long long)(after - size), (unsigned long long)need));
  }
  if (!s->visible) {
    PetscCheck(rename(s->tmp, s->path) == 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "%s: cannot rename %s to %s (%s)",
               s->opt, s->tmp, s->path, strerror(errno));
    s->visible = PETSC_TRUE;
  }
  PetscFunctionReturn(0);
}

static PetscErrorCode StreamFree(IOStream s)
{
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < s->ntab; i++) PetscCall(PetscFree(s->tab[i].buf));
  for (PetscInt i = 0; i < s->nattr; i++) PetscCall(PetscFree(s->attr[i].s));
  PetscCall(PetscFree(s));
  PetscFunctionReturn(0);
}

PetscErrorCode IOStreamDestroy(IOStream *stream)
{
  IOStream       s = *stream;
  hsize_t        size = 0;
  struct stat    st;
  PetscErrorCode ierr;

  PetscFunctionBeginUser;
  if (!s) PetscFunctionReturn(0);
  ierr = IOStreamFlush(s); /* on failure (reported there) the stream is closed as after any failed flush */
  if (ierr) {
    PetscCall(IOStreamAbort(stream));
    PetscFunctionReturn(ierr);
  }
  IOCallHDF5(H5Fget_filesize(s->f, &size));
  for (PetscInt i = 0; i < s->ntab; i++) IOCallHDF5(H5Dclose(s->tab[i].d));
  IOCallHDF5(H5Fclose(s->f));
  /* the reservation of the last flush, past HDF5's end */
  if (stat(s->path, &st) == 0 && (hsize_t)st.st_size > size)
    PetscCheck(truncate(s->path, (off_t)size) == 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE,
               "%s %s: cannot trim the file to %llu bytes (%s)", s->opt, s->path, (unsigned long long)size,
               strerror(errno));
  PetscCall(StreamFree(s));
  *stream = NULL;
  PetscFunctionReturn(0);
}

/* After a failed flush HDF5 may hold changes it could not write (or, when the reservation failed, none), and it
   writes what it holds when the file is closed. The descriptor is first pointed at an anonymous memory file, so that
   closing writes nothing more to the disk and the file keeps its last flush; HDF5 reads nothing at the close. */
PetscErrorCode IOStreamAbort(IOStream *stream)
{
  IOStream    s = *stream;
  hsize_t     size = 0;
  struct stat st;

  PetscFunctionBeginUser;
  if (!s) PetscFunctionReturn(0);
  if (H5Fget_filesize(s->f, &size) < 0) size = 0;
  if (s->broken) {
    const int fd = StreamDescriptor(s);
#if defined(__linux__)
    const int m = memfd_create("orbitfind-stream-abort", 0);
#else
    const int m = open("/dev/null", O_WRONLY);
#endif
    if (fd >= 0 && m >= 0) (void)dup2(m, fd);
    if (m >= 0) (void)close(m);
  }
  PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, NULL));
  for (PetscInt i = 0; i < s->ntab; i++)
    if (s->tab[i].d >= 0) (void)H5Dclose(s->tab[i].d);
  (void)H5Fclose(s->f);
  PetscCall(PetscPopErrorHandler());
  if (!s->visible) (void)remove(s->tmp);
  /* past HDF5's end (taken before the close) lies only space that a flush reserved: nothing refers to it */
  else if (size && stat(s->path, &st) == 0 && (hsize_t)st.st_size > size) {
    const int e = truncate(s->path, (off_t)size); /* a failure leaves zeros past HDF5's end, which readers ignore */
    (void)e;
  }
  PetscCall(StreamFree(s));
  *stream = NULL;
  PetscFunctionReturn(0);
}

/* Reading goes through the HDF5 C API (one hyperslab per request: a row of a 10^5-row table costs one read), with a
   message for every way a file can be unusable: missing, not HDF5, damaged or truncated, a missing group, dataset
   or attribute, a dataset of the wrong shape, rows that cannot be read. */
static PetscErrorCode OpenRead(const char *path, hid_t *fid)
{
  PetscBool exists;
  htri_t    is;

  PetscFunctionBeginUser;
  PetscCall(PetscTestFile(path, 'r', &exists));
  PetscCheck(exists, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "cannot read file %s (missing or unreadable)", path);
  is = H5Fis_hdf5(path);
  PetscCheck(is > 0, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "%s: not an HDF5 file", path);
  *fid = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
  PetscCheck(*fid >= 0, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "%s: a damaged or truncated HDF5 file (HDF5 cannot open it)", path);
  PetscFunctionReturn(0);
}

PetscErrorCode IOCheckInputFile(const char *path)
{
  hid_t fid;

  PetscFunctionBeginUser;
  PetscCall(OpenRead(path, &fid));
  IOCallHDF5(H5Fclose(fid));
  PetscFunctionReturn(0);
}

static PetscErrorCode HasObject(hid_t, const char *, PetscBool *);

PetscErrorCode IOFileHasObject(const char *path, const char *obj, PetscBool *has)
{
  hid_t fid;

  PetscFunctionBeginUser;
  *has = PETSC_FALSE;
  if (H5Fis_hdf5(path) <= 0) PetscFunctionReturn(0);
  fid = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
  if (fid < 0) PetscFunctionReturn(0);
  PetscCall(HasObject(fid, obj, has));
  IOCallHDF5(H5Fclose(fid));
  PetscFunctionReturn(0);
}

/* whether the object at the absolute path obj ("/a/b") exists, checked link by link */
static PetscErrorCode HasObject(hid_t fid, const char *obj, PetscBool *has)
{
  char part[PETSC_MAX_PATH_LEN];

  PetscFunctionBeginUser;
  *has = PETSC_TRUE;
  for (const char *c = obj + 1; *has; c++)
    if (*c == '/' || *c == '\0') {
      PetscCall(PetscStrncpy(part, obj, (size_t)(c - obj) + 1));
      *has = H5Lexists(fid, part, H5P_DEFAULT) > 0 ? PETSC_TRUE : PETSC_FALSE;
      if (!*c) break;
    }
  PetscFunctionReturn(0);
}

/* attribute name of object obj as a native int (PETSC_INT) or double (PETSC_REAL) */
static PetscErrorCode ReadAttr(hid_t fid, const char *path, const char *obj, const char *name, PetscDataType type,
                               void *x)
{
  PetscBool has;
  hid_t     a;
  herr_t    e;
  int       iv;

  PetscFunctionBeginUser;
  PetscCall(HasObject(fid, obj, &has));
  PetscCheck(has, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "%s: no %s in the file", path, obj);
  PetscCheck(H5Aexists_by_name(fid, obj, name, H5P_DEFAULT) > 0, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "%s: no attribute %s on %s", path, name, obj);
  a = H5Aopen_by_name(fid, obj, name, H5P_DEFAULT, H5P_DEFAULT);
  PetscCheck(a >= 0, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "%s: the attribute %s of %s cannot be read", path,
             name, obj);
  if (type == PETSC_INT) {
    e = H5Aread(a, H5T_NATIVE_INT, &iv);
    *(PetscInt *)x = iv;
  } else e = H5Aread(a, H5T_NATIVE_DOUBLE, x);
  (void)H5Aclose(a);
  PetscCheck(e >= 0, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "%s: the attribute %s of %s cannot be read as a number", path, name, obj);
  PetscFunctionReturn(0);
}

PetscErrorCode IOReadAttributeReal(const char *path, const char *obj, const char *name, PetscReal *x)
{
  hid_t fid;

  PetscFunctionBeginUser;
  PetscCall(OpenRead(path, &fid));
  PetscCall(ReadAttr(fid, path, obj, name, PETSC_REAL, x));
  IOCallHDF5(H5Fclose(fid));
  PetscFunctionReturn(0);
}

/* Opens the table group/name: its rows (the "rows" attribute, which counts the rows complete when the file was
   written; the dataset may have more) and its values per row (*cols: columns times block size). */
static PetscErrorCode TableOpen(hid_t fid, const char *path, const char *group, const char *name, hid_t *dset,
                                PetscInt *rows, PetscInt *cols)
{
  char      obj[PETSC_MAX_PATH_LEN];
  PetscBool has;
  hid_t     space;
  hsize_t   dims[3];
  int       nd;

  PetscFunctionBeginUser;
  PetscCall(PetscSNPrintf(obj, sizeof(obj), "%s/%s", group, name));
  PetscCall(HasObject(fid, obj, &has));
  PetscCheck(has, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "%s: no dataset %s (not a file written by orbitfind, orbitevolve or orbitcont?)", path, obj);
  *dset = H5Dopen2(fid, obj, H5P_DEFAULT);
  PetscCheck(*dset >= 0, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "%s: %s is not a dataset or cannot be opened",
             path, obj);
  space = H5Dget_space(*dset);
  nd    = space >= 0 ? H5Sget_simple_extent_ndims(space) : -1;
  if (nd >= 1 && nd <= 3) (void)H5Sget_simple_extent_dims(space, dims, NULL);
  if (space >= 0) (void)H5Sclose(space);
  PetscCheck(nd >= 1 && nd <= 3, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "%s: %s has %d dimensions, expected 1 to 3 (rows x columns [x block])", path, obj, nd);
  *cols = 1;
  for (int d = 1; d < nd; d++) *cols *= (PetscInt)dims[d];
  if (H5Aexists(*dset, "rows") > 0) {
    PetscCall(ReadAttr(fid, path, obj, "rows", PETSC_INT, rows));
    PetscCheck(*rows >= 0 && (hsize_t)*rows <= dims[0], PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
               "%s: %s has %" PetscInt_FMT " rows by its attribute but %llu in the file (a damaged file)", path, obj,
               *rows, (unsigned long long)dims[0]);
  } else *rows = (PetscInt)dims[0];
  PetscFunctionReturn(0);
}

/* rows first .. first + count - 1 of an open table into data (count x cols, allocated by the caller) */
static PetscErrorCode TableRead(hid_t dset, const char *path, const char *obj, PetscInt first, PetscInt count,
                                PetscInt cols, PetscReal data[])
{
  hid_t   space, mem;
  hsize_t start[3] = {(hsize_t)first, 0, 0}, cnt[3], dims[3], n = (hsize_t)(count * cols);
  int     nd;
  herr_t  e;

  PetscFunctionBeginUser;
  if (!count) PetscFunctionReturn(0);
  space = H5Dget_space(dset);
  nd    = H5Sget_simple_extent_ndims(space);
  (void)H5Sget_simple_extent_dims(space, dims, NULL);
  cnt[0] = (hsize_t)count;
  for (int d = 1; d < nd; d++) cnt[d] = dims[d];
  e   = H5Sselect_hyperslab(space, H5S_SELECT_SET, start, NULL, cnt, NULL);
  mem = H5Screate_simple(1, &n, NULL);
  if (e >= 0) e = H5Dread(dset, H5T_NATIVE_DOUBLE, mem, space, H5P_DEFAULT, data);
  (void)H5Sclose(mem);
  (void)H5Sclose(space);
  PetscCheck(e >= 0, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "%s: rows %" PetscInt_FMT " to %" PetscInt_FMT " of %s cannot be read (a damaged or truncated file)", path,
             first, first + count - 1, obj);
  PetscFunctionReturn(0);
}

PetscErrorCode IOReadTable(const char *path, const char *group, const char *name, PetscInt *rows, PetscInt *cols,
                           PetscReal **data)
{
  hid_t fid, dset;
  char  obj[PETSC_MAX_PATH_LEN];

  PetscFunctionBeginUser;
  PetscCall(OpenRead(path, &fid));
  PetscCall(PetscSNPrintf(obj, sizeof(obj), "%s/%s", group, name));
  PetscCall(TableOpen(fid, path, group, name, &dset, rows, cols));
  PetscCall(PetscMalloc1(PetscMax(*rows * *cols, 1), data));
  PetscCall(TableRead(dset, path, obj, 0, *rows, *cols, *data));
  IOCallHDF5(H5Dclose(dset));
  IOCallHDF5(H5Fclose(fid));
  PetscFunctionReturn(0);
}

PetscErrorCode IOReadTableRow(const char *path, const char *group, const char *name, PetscInt k, PetscInt *rows,
                              PetscInt *cols, PetscReal **data)
{
  hid_t fid, dset;
  char  obj[PETSC_MAX_PATH_LEN];

  PetscFunctionBeginUser;
  PetscCall(OpenRead(path, &fid));
  PetscCall(PetscSNPrintf(obj, sizeof(obj), "%s/%s", group, name));
  PetscCall(TableOpen(fid, path, group, name, &dset, rows, cols));
  PetscCheck(k >= 0 && k < *rows, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "%s: %s has %" PetscInt_FMT " rows, no row %" PetscInt_FMT, path, obj, *rows, k);
  PetscCall(PetscMalloc1(PetscMax(*cols, 1), data));
  PetscCall(TableRead(dset, path, obj, k, 1, *cols, *data));
  IOCallHDF5(H5Dclose(dset));
  IOCallHDF5(H5Fclose(fid));
  PetscFunctionReturn(0);
}

/* spec = "path[:k]". Finds /orbit, /trajectory or /branch, checks N and dim against the filament, returns row k of
   the positions (default: first orbit state, last trajectory snapshot, last branch point) and its time (0 for orbits
   and branch points). Only that row is read. */
PetscErrorCode IOReadState(Filament fil, const char *spec, PetscReal R[], PetscReal *t, char group[], size_t glen)
{
  char      path[PETSC_MAX_PATH_LEN], *colon, grp[32], obj[64];
  PetscInt  k = PETSC_MIN_INT, rows, cols, Nf, dimf, N, dim;
  hid_t     fid, dset;
  PetscBool has;

  PetscFunctionBeginUser;
  PetscCall(PetscStrncpy(path, spec, sizeof(path)));
  colon = strrchr(path, ':');
  if (colon) {
    char     *end;
    long long val = strtoll(colon + 1, &end, 10);
    PetscCheck(*end == '\0' && end != colon + 1, PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
               "file:%s: the snapshot after ':' must be an integer", spec);
    PetscCheck(val > PETSC_MIN_INT && val <= PETSC_MAX_INT, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
               "file:%s: snapshot %lld out of range", spec, val);
    k      = (PetscInt)val;
    *colon = '\0';
  }
  PetscCall(OpenRead(path, &fid));
  { /* the first of the groups that hold positions per row: an orbit's states, a trajectory's snapshots, a branch's
       points */
    const char *groups[] = {"/orbit", "/trajectory", "/branch"};
    has                  = PETSC_FALSE;
    for (PetscInt g = 0; g < 3 && !has; g++) {
      PetscCall(HasObject(fid, groups[g], &has));
      if (has) PetscCall(PetscStrncpy(grp, groups[g], sizeof(grp)));
    }
    PetscCheck(has, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
               "%s: none of /orbit, /trajectory, /branch found: not an orbitfind, orbitevolve or orbitcont file", path);
  }
  PetscCall(ReadAttr(fid, path, grp, "N", PETSC_INT, &Nf));
  PetscCall(ReadAttr(fid, path, grp, "dim", PETSC_INT, &dimf));
  PetscCall(FilamentGetBeads(fil, &N, &dim));
  PetscCheck(Nf == N && dimf == dim, PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
             "%s has N = %" PetscInt_FMT ", dim = %" PetscInt_FMT " but this run has -N %" PetscInt_FMT
             " -dim %" PetscInt_FMT ": pass the file's -N/-dim",
             path, Nf, dimf, N, dim);
  PetscCall(TableOpen(fid, path, grp, "positions", &dset, &rows, &cols));
  PetscCheck(cols == N * dim, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "%s: %s/positions has %" PetscInt_FMT " values per row, expected %" PetscInt_FMT, path, grp, cols,
             N * dim);
  if (k == PETSC_MIN_INT) k = !strcmp(grp, "/orbit") ? 0 : rows - 1;
  PetscCheck(k >= -rows && k < rows, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "file:%s: snapshot %" PetscInt_FMT " out of range [-%" PetscInt_FMT ", %" PetscInt_FMT ")", spec, k, rows,
             rows);
  if (k < 0) k += rows;
  PetscCall(PetscSNPrintf(obj, sizeof(obj), "%s/positions", grp));
  PetscCall(TableRead(dset, path, obj, k, 1, cols, R));
  IOCallHDF5(H5Dclose(dset));
  for (PetscInt i = 0; i < cols; i++)
    PetscCheck(!PetscIsInfOrNanReal(R[i]), PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
               "%s: row %" PetscInt_FMT " of %s/positions contains NaN or Inf", path, k, grp);
  if (t) {
    *t = 0;
    if (!strcmp(grp, "/trajectory")) {
      PetscInt trows, one;
      PetscCall(TableOpen(fid, path, grp, "time", &dset, &trows, &one));
      PetscCheck(one == 1 && trows > k, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
                 "%s: %s/time has %" PetscInt_FMT " rows of %" PetscInt_FMT ", expected at least %" PetscInt_FMT
                 " of 1",
                 path, grp, trows, one, k + 1);
      PetscCall(TableRead(dset, path, "/trajectory/time", k, 1, 1, t));
      IOCallHDF5(H5Dclose(dset));
    }
  }
  IOCallHDF5(H5Fclose(fid));
  if (group) PetscCall(PetscStrncpy(group, grp, glen));
  PetscFunctionReturn(0);
}

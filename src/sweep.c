/* Sweep (include/sweep.h): the phases of the filament over a list of (mu, sigma) points, one HDF5 file per point,
   point i on rank i mod size (or batches of consecutive points of one sigma as Ensembles), rank 0 assembling the
   summary. */
#include <sweep.h>
#include <filament.h>
#include <integrator.h>
#include <ensemble.h>
#include <io.h>
#include <phase.h>
#include <sys/stat.h>
#include <errno.h>
#include <stdlib.h>
#include <unistd.h>
#include <private/options.h>

#define SWEEP_MAX 4096

struct _p_Sweep {
  MPI_Comm    comm;
  PetscMPIInt rank, size;
  PetscBool   help, setupcalled;
  /* the options: the axes as given (-sweep_mu, -sweep_sigma: values, or lo,hi,n with -sweep_*_range) and the point
     list (-sweep_points), expanded into mu[] and sigma[] by SweepSetUp */
  PetscInt  naxis[2]; /* values of mu, sigma; 0: axis not given */
  PetscBool axis_range[2];
  PetscReal axis[2][SWEEP_MAX], range[2][3];
  PetscReal pts[2 * SWEEP_MAX];
  PetscInt  npt;
  PetscBool ptset, devsel;
  PetscInt  periods, strobe;
  PetscInt  batch; /* -sweep_batch: points of one sigma integrated together as an Ensemble (1: each alone) */
  char      dir[PETSC_MAX_PATH_LEN], summary[PETSC_MAX_PATH_LEN];
  PetscReal ckpt;
  PetscBool assemble, retry_failed, progress, quiet;
  Phase     phase;
  /* set up */
  PetscInt   npts, nmu, nsigma; /* nmu = nsigma = 0 for a point list */
  PetscReal *mu, *sigma;
  PetscInt   N, dim;
  char       integ[256]; /* integrator description of this run: part of a point's signature */
  /* the run's outcome */
  PetscInt  nbad;     /* points rank 0 found failed or missing */
  PetscBool fallback; /* a point file or the summary went to a fallback file (the message names it) */
};

/* What decides a point's trajectory, from the Filament's getters; the start perturbation has no public getter, so
   that one field is read through the private header (the only use of it here). */
typedef struct {
  PetscInt             N, dim, perturb_mode;
  PetscReal            mu, sigma, K, d_over_a, angle_degrees, perturb;
  FilamentFlow         flow;
  FilamentHydro        hydro;
  FilamentMobilityType mobtype;
} Model;

static PetscErrorCode ModelGet(Filament fil, Model *m)
{
  PetscReal angle;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetBeads(fil, &m->N, &m->dim));
  PetscCall(FilamentGetParameters(fil, &m->mu, &m->sigma, &m->K, &m->d_over_a));
  PetscCall(FilamentGetInitAngle(fil, &angle));
  PetscCall(FilamentGetFlow(fil, &m->flow));
  PetscCall(FilamentGetHydro(fil, &m->hydro));
  PetscCall(FilamentGetMobilityType(fil, &m->mobtype));
  m->angle_degrees = angle * 180 / PETSC_PI;
  PetscCall(FilamentGetInitPerturbation(fil, &m->perturb, &m->perturb_mode));
  PetscFunctionReturn(0);
}

/* A point's stored run: snapshots nm + 1 with n the periods done. */
typedef struct {
  PetscInt   N, dim, nc, done, cap; /* cap: periods allocated */
  PetscReal *time, *kappa, *cen, *ang, *pos; /* pos: positions at the period ends only, (done + 1) x N x dim */
  PetscReal  wall;
  PetscInt   steps, rhs;
  char       status[16], message[1024];
} PointData;

static PetscErrorCode PointPath(Sweep sw, PetscInt i, char path[], size_t len)
{
  PetscFunctionBeginUser;
  PetscCall(PetscSNPrintf(path, len, "%s/mu%.10g_sigma%.10g.h5", sw->dir, (double)sw->mu[i], (double)sw->sigma[i]));
  PetscFunctionReturn(0);
}

static PetscErrorCode PointDataAlloc(PointData *d, PetscInt N, PetscInt dim, PetscInt periods, PetscInt m)
{
  const PetscInt ns = periods * m + 1;

  PetscFunctionBeginUser;
  d->N   = N;
  d->dim = dim;
  d->nc  = N - 2;
  d->cap = periods;
  PetscCall(PetscCalloc5(ns, &d->time, ns * (N - 2), &d->kappa, ns * 3, &d->cen, ns, &d->ang, (periods + 1) * N * dim,
                         &d->pos));
  PetscFunctionReturn(0);
}

static PetscErrorCode PointDataFree(PointData *d)
{
  PetscFunctionBeginUser;
  PetscCall(PetscFree5(d->time, d->kappa, d->cen, d->ang, d->pos));
  PetscFunctionReturn(0);
}

/* snapshot j: curvature, centroid, direction of bond 0 (unwrapped against snapshot j - 1) */
static PetscErrorCode Observe(Filament fil, PointData *d, PetscInt j, PetscReal t, const PetscReal R[])
{
  const PetscInt N = d->N, dim = d->dim;
  PetscReal      phi;

  PetscFunctionBeginUser;
  d->time[j] = t;
  PetscCall(FilamentCurvature(fil, R, &d->kappa[j * d->nc]));
  for (PetscInt c = 0; c < 3; c++) {
    PetscReal s = 0;
    if (c < dim)
      for (PetscInt i = 0; i < N; i++) s += R[i * dim + c];
    d->cen[j * 3 + c] = s / N;
  }
  phi = PetscAtan2Real(R[dim + 1] - R[1], R[dim] - R[0]);
  if (j > 0) {
    PetscReal dphi = phi - d->ang[j - 1];
    dphi        = dphi - 2 * PETSC_PI * PetscFloorReal((dphi + PETSC_PI) / (2 * PETSC_PI));
    phi         = d->ang[j - 1] + dphi;
  }
  d->ang[j] = phi;
  PetscFunctionReturn(0);
}

static PetscErrorCode ReadAttrString(PetscViewer v, const char *path, const char *name, char buf[], size_t len)
{
  PetscBool has;
  char     *s;

  PetscFunctionBeginUser;
  PetscCall(PetscViewerHDF5HasAttribute(v, "/point", name, &has));
  PetscCheck(has, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "%s: no attribute %s on /point (not an orbitsweep point file?)", path, name);
  PetscCall(PetscViewerHDF5ReadAttribute(v, "/point", name, PETSC_STRING, NULL, &s));
  PetscCall(PetscStrncpy(buf, s, len));
  PetscCall(PetscFree(s));
  PetscFunctionReturn(0);
}

static PetscErrorCode ReadAttr(PetscViewer v, const char *path, const char *name, PetscDataType t, void *x)
{
  PetscBool has;

  PetscFunctionBeginUser;
  PetscCall(PetscViewerHDF5HasAttribute(v, "/point", name, &has));
  PetscCheck(has, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "%s: no attribute %s on /point (not an orbitsweep point file?)", path, name);
  PetscCall(PetscViewerHDF5ReadAttribute(v, "/point", name, t, NULL, x));
  PetscFunctionReturn(0);
}

/* The attributes that decide the trajectory must equal this run's (the backend, -mobility_type, may differ). */
static PetscErrorCode CheckSignature(PetscViewer v, const char *path, Sweep sw, Filament fil)
{
  const char *rn[] = {"mu", "sigma", "K", "d_over_a", "init_angle_degrees", "init_perturb"};
  PetscReal   want[6], got;
  PetscInt    N, dim, iv;
  char        s[256];
  Model       md;

  PetscFunctionBeginUser;
  PetscCall(ModelGet(fil, &md));
  want[0] = md.mu;
  want[1] = md.sigma;
  want[2] = md.K;
  want[3] = md.d_over_a;
  want[4] = md.angle_degrees;
  want[5] = md.perturb;
  PetscCall(ReadAttr(v, path, "N", PETSC_INT, &N));
  PetscCall(ReadAttr(v, path, "dim", PETSC_INT, &dim));
  PetscCheck(N == md.N && dim == md.dim, PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
             "%s was computed with N = %" PetscInt_FMT ", dim = %" PetscInt_FMT "; this run has -N %" PetscInt_FMT
             " -dim %" PetscInt_FMT ": use another -sweep_dir or the same model options",
             path, N, dim, md.N, md.dim);
  for (PetscInt k = 0; k < 6; k++) {
    PetscCall(ReadAttr(v, path, rn[k], PETSC_REAL, &got));
    PetscCheck(got == want[k], PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
               "%s was computed with %s = %.17g; this run has %.17g: use another -sweep_dir or the same model options",
               path, rn[k], (double)got, (double)want[k]);
  }
  PetscCall(ReadAttr(v, path, "init_perturb_mode", PETSC_INT, &iv));
  PetscCheck(iv == md.perturb_mode, PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
             "%s was computed with init_perturb_mode = %" PetscInt_FMT "; this run has %" PetscInt_FMT
             ": use another -sweep_dir or the same model options",
             path, iv, md.perturb_mode);
  PetscCall(ReadAttr(v, path, "strobe", PETSC_INT, &iv));
  PetscCheck(iv == sw->strobe, PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
             "%s was computed with -sweep_strobe %" PetscInt_FMT "; this run has %" PetscInt_FMT
             ": use another -sweep_dir or the same -sweep_strobe",
             path, iv, sw->strobe);
  PetscCall(ReadAttrString(v, path, "flow", s, sizeof(s)));
  PetscCheck(!strcmp(s, FilamentFlows[md.flow]), PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
             "%s was computed with -flow %s; this run has -flow %s", path, s, FilamentFlows[md.flow]);
  PetscCall(ReadAttrString(v, path, "hydro", s, sizeof(s)));
  PetscCheck(!strcmp(s, FilamentHydros[md.hydro]), PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
             "%s was computed with -hydro %s; this run has -hydro %s", path, s, FilamentHydros[md.hydro]);
  PetscCall(ReadAttrString(v, path, "integrator", s, sizeof(s)));
  PetscCheck(!strcmp(s, sw->integ), PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
             "%s was computed with integrator '%s'; this run has '%s': use another -sweep_dir or the same -integ_ "
             "options",
             path, s, sw->integ);
  PetscFunctionReturn(0);
}

/* The attributes of a point file, checked against this run (CheckSignature) */
static PetscErrorCode PointReadAttributes(PetscViewer v, const char *path, Sweep sw, Filament fil, PointData *d,
                                          PetscInt *done)
{
  PetscFunctionBeginUser;
  PetscCall(CheckSignature(v, path, sw, fil));
  PetscCall(ReadAttr(v, path, "periods", PETSC_INT, done));
  PetscCall(ReadAttrString(v, path, "status", d->status, sizeof(d->status)));
  PetscCall(ReadAttrString(v, path, "message", d->message, sizeof(d->message)));
  PetscCall(ReadAttr(v, path, "wall_time", PETSC_REAL, &d->wall));
  PetscCall(ReadAttr(v, path, "steps", PETSC_INT, &d->steps));
  PetscCall(ReadAttr(v, path, "rhs_evaluations", PETSC_INT, &d->rhs));
  PetscFunctionReturn(0);
}

/* Reads a point file into d (allocated for max(periods stored, cap) periods). A file of another model or a damaged
   one is a user error that ends the program: the viewer and the table read are freed before it returns (the
   caller frees d). */
static PetscErrorCode PointRead(const char *path, Sweep sw, Filament fil, PetscInt cap, PointData *d)
{
  PetscViewer    v;
  PetscInt       done, rows, cols, N, dim, m = sw->strobe;
  PetscReal     *buf;
  const char    *tab[] = {"time", "curvature", "centroid", "angle", "positions"};
  PetscErrorCode ierr;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetBeads(fil, &N, &dim));
  IOCallOption("-sweep_dir", IOCheckInputFile(path));
  PetscCall(PetscViewerHDF5Open(PETSC_COMM_SELF, path, FILE_MODE_READ, &v));
  ierr = PointReadAttributes(v, path, sw, fil, d, &done);
  PetscCall(PetscViewerDestroy(&v));
  PetscCall(ierr); /* reported already */
  {
    char      st[16], msg[1024];
    PetscReal w;
    PetscInt  s, r;
    PetscCall(PetscStrncpy(st, d->status, sizeof(st)));
    PetscCall(PetscStrncpy(msg, d->message, sizeof(msg)));
    w = d->wall;
    s = d->steps;
    r = d->rhs;
    PetscCall(PointDataAlloc(d, N, dim, PetscMax(done, cap), m));
    PetscCall(PetscStrncpy(d->status, st, sizeof(d->status)));
    PetscCall(PetscStrncpy(d->message, msg, sizeof(d->message)));
    d->wall  = w;
    d->steps = s;
    d->rhs   = r;
  }
  d->done = done;
  for (PetscInt t = 0; t < 5; t++) {
    const PetscInt wrows = t == 4 ? done + 1 : done * m + 1;
    const PetscInt wcols = t == 0 || t == 3 ? 1 : (t == 1 ? N - 2 : (t == 2 ? 3 : N * dim));
    PetscReal     *dst   = t == 0 ? d->time : (t == 1 ? d->kappa : (t == 2 ? d->cen : (t == 3 ? d->ang : d->pos)));
    IOCallOption("-sweep_dir", IOReadTable(path, "/point", tab[t], &rows, &cols, &buf));
    if (rows != wrows || cols != wcols) PetscCall(PetscFree(buf)); /* for the error below */
    PetscCheck(rows == wrows && cols == wcols, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
               "%s: /point/%s is %" PetscInt_FMT " x %" PetscInt_FMT ", expected %" PetscInt_FMT " x %" PetscInt_FMT,
               path, tab[t], rows, cols, wrows, wcols);
    PetscCall(PetscArraycpy(dst, buf, rows * cols));
    PetscCall(PetscFree(buf));
  }
  PetscFunctionReturn(0);
}

typedef struct {
  Sweep            sw;
  Filament         fil;
  const PointData *d;
  const char      *status, *message;
} PointWriteCtx;

static PetscErrorCode PointWriteContent(IOFile f, void *ctx)
{
  const PointWriteCtx *c   = (const PointWriteCtx *)ctx;
  Sweep                sw  = c->sw;
  const PointData     *d   = c->d;
  Filament             fil = c->fil;
  const char          *status = c->status, *message = c->message;
  const PetscInt       m = sw->strobe, ns = d->done * m + 1;
  Model                md;

  PetscFunctionBeginUser;
  PetscCall(ModelGet(fil, &md));
  PetscCall(IOWriteTable(f, "/point", "time", ns, 1, 1, d->time));
  PetscCall(IOWriteTable(f, "/point", "curvature", ns, d->nc, 1, d->kappa));
  PetscCall(IOWriteTable(f, "/point", "centroid", ns, 3, 1, d->cen));
  PetscCall(IOWriteTable(f, "/point", "angle", ns, 1, 1, d->ang));
  PetscCall(IOWriteTable(f, "/point", "positions", d->done + 1, d->N, d->dim, d->pos));
  PetscCall(IOWriteFilament(f, "/point", fil));
  PetscCall(IOWriteAttributeReal(f, "/point", "init_perturb", md.perturb));
  PetscCall(IOWriteAttributeInt(f, "/point", "init_perturb_mode", md.perturb_mode));
  PetscCall(IOWriteAttributeString(f, "/point", "mobility_type", FilamentMobilityTypes[md.mobtype]));
  PetscCall(IOWriteAttributeString(f, "/point", "integrator", sw->integ));
  PetscCall(IOWriteAttributeInt(f, "/point", "strobe", m));
  PetscCall(IOWriteAttributeInt(f, "/point", "periods", d->done));
  PetscCall(IOWriteAttributeInt(f, "/point", "periods_requested", sw->periods));
  PetscCall(IOWriteAttributeString(f, "/point", "status", status));
  PetscCall(IOWriteAttributeString(f, "/point", "message", message));
  PetscCall(IOWriteAttributeReal(f, "/point", "wall_time", d->wall));
  PetscCall(IOWriteAttributeInt(f, "/point", "steps", d->steps));
  PetscCall(IOWriteAttributeInt(f, "/point", "rhs_evaluations", d->rhs));
  PetscCall(PhaseWriteAttributes(sw->phase, f, "/point"));
  if (d->done >= 2) { /* classification of what is there (the summary reclassifies with its own options) */
    PhaseResult    r;
    PetscErrorCode ierr;
    PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, NULL));
    ierr = PhaseClassify(sw->phase, d->done, m, d->nc, d->kappa, d->cen, d->ang, &r);
    PetscCall(PetscPopErrorHandler());
    if (!ierr) PetscCall(PhaseResultWrite(&r, f, "/point"));
  }
  PetscFunctionReturn(0);
}

static PetscErrorCode PointWrite(const char *path, Sweep sw, Filament fil, const PointData *d, const char *status,
                                 const char *message)
{
  PointWriteCtx c = {sw, fil, d, status, message};
  PetscBool     fell;

  PetscFunctionBeginUser;
  PetscCall(IOWriteFile("-sweep_dir", path, PointWriteContent, &c, NULL, 0, &fell));
  if (fell) sw->fallback = PETSC_TRUE;
  PetscFunctionReturn(0);
}

/* The model of point i: every model option from the command line, then this point's mu and sigma. */
static PetscErrorCode PointFilament(Sweep sw, PetscInt i, Filament *fil)
{
  PetscReal mu, sigma, K, da;

  PetscFunctionBeginUser;
  PetscCall(FilamentCreate(PETSC_COMM_SELF, fil));
  PetscCall(FilamentSetFromOptions(*fil));
  PetscCall(FilamentGetParameters(*fil, &mu, &sigma, &K, &da));
  PetscCall(FilamentSetParameters(*fil, sw->mu[i], sw->sigma[i], K, da));
  PetscCall(FilamentSetUp(*fil));
  PetscFunctionReturn(0);
}

/* Integrates periods d->done + 1 .. sw->periods; snapshot j covers [(j-1) T/m, j T/m] from the step -integ_dt0, as in
   orbitevolve, so a continued run equals an uninterrupted one bitwise. Checkpoints at period ends. */
static PetscErrorCode PointIntegrate(Sweep sw, PetscInt i, const char *path, Filament fil, Integrator in, PointData *d)
{
  const PetscInt  m = sw->strobe, n = d->N * d->dim;
  const PetscInt  kstart = d->done, steps0 = d->steps, rhs0 = d->rhs;
  PetscReal       T, *R0, *R1;
  PetscLogDouble  ts, tlast, tnow, wall0 = d->wall;
  IntegratorStats st;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetPeriod(fil, &T));
  PetscCall(PetscMalloc2(n, &R0, n, &R1));
  PetscCall(PetscArraycpy(R0, &d->pos[d->done * n], n));
  PetscCall(PetscTime(&ts));
  tlast = ts;
  for (PetscInt k = d->done + 1; k <= sw->periods; k++) {
    for (PetscInt s = 1; s <= m; s++) {
      const PetscInt j = (k - 1) * m + s;
      PetscErrorCode  ierr = IntegratorIntegrate(in, (j - 1) * T / m, j * T / m, R0, R1);
      if (ierr) { /* a failed integration: the caller records the point as failed; the work space goes first */
        PetscCall(PetscFree2(R0, R1));
        PetscFunctionReturn(ierr);
      }
      PetscCall(Observe(fil, d, j, j * T / m, R1));
      PetscCall(PetscArraycpy(R0, R1, n));
    }
    PetscCall(PetscArraycpy(&d->pos[k * n], R1, n));
    d->done = k;
    PetscCall(PetscTime(&tnow));
    PetscCall(IntegratorGetStats(in, &st));
    d->wall  = wall0 + (tnow - ts);
    d->steps = steps0 + st.steps;
    d->rhs   = rhs0 + st.rhs;
    if (sw->progress)
      PetscCall(PetscFPrintf(PETSC_COMM_SELF, PETSC_STDERR,
                             "orbitsweep[%d]: point %" PetscInt_FMT " (mu %g, sigma %g) period %" PetscInt_FMT
                             " of %" PetscInt_FMT ", %.1f s, remaining ~%.1f s\n",
                             sw->rank, i, (double)sw->mu[i], (double)sw->sigma[i], k, sw->periods, tnow - ts,
                             (tnow - ts) * (sw->periods - k) / (k - kstart)));
    if (IOInterrupted() && k < sw->periods) { /* SIGINT/SIGTERM: the point as far as it got, continued by a rerun */
      PetscCall(PointWrite(path, sw, fil, d, "partial", "interrupted"));
      break;
    }
    if (tnow - tlast > sw->ckpt && k < sw->periods) {
      PetscCall(PointWrite(path, sw, fil, d, "partial", "checkpoint"));
      tlast = tnow;
    }
  }
  PetscCall(PetscFree2(R0, R1));
  PetscFunctionReturn(0);
}

/* Point i's model and stored run: *need is false when its file says it is done (complete, or failed without
   -sweep_retry_failed), and then fil and d are freed; otherwise d holds the periods done (0 for a fresh start). */
static PetscErrorCode PointPrepare(Sweep sw, PetscInt i, Filament *fil, PointData *d, PetscBool *need)
{
  char      path[PETSC_MAX_PATH_LEN];
  PetscBool exists;

  PetscFunctionBeginUser;
  *need = PETSC_TRUE;
  PetscCall(PointPath(sw, i, path, sizeof(path)));
  PetscCall(PointFilament(sw, i, fil));
  PetscCall(PetscMemzero(d, sizeof(*d)));
  PetscCall(PetscTestFile(path, 'r', &exists));
  if (exists) {
    PetscErrorCode ierr = PointRead(path, sw, *fil, sw->periods, d);
    if (ierr) { /* a file this run cannot continue: a user error that ends the program */
      PetscCall(PointDataFree(d));
      PetscCall(FilamentDestroy(fil));
      PetscCall(ierr); /* reported already */
    }
    if (d->done >= sw->periods || (!strcmp(d->status, "failed") && !sw->retry_failed)) {
      if (!sw->quiet)
        PetscCall(PetscFPrintf(PETSC_COMM_SELF, PETSC_STDOUT,
                               "orbitsweep[%d]: point %" PetscInt_FMT " (mu %g, sigma %g): %s with %" PetscInt_FMT
                               " periods in %s, skipped\n",
                               sw->rank, i, (double)sw->mu[i], (double)sw->sigma[i], d->status, d->done, path));
      PetscCall(PointDataFree(d));
      PetscCall(FilamentDestroy(fil));
      *need = PETSC_FALSE;
      PetscFunctionReturn(0);
    }
    if (!strcmp(d->status, "failed")) { /* retry from the start */
      PetscCall(PointDataFree(d));
      PetscCall(PetscMemzero(d, sizeof(*d)));
      exists = PETSC_FALSE;
    } else if (!sw->quiet)
      PetscCall(PetscFPrintf(PETSC_COMM_SELF, PETSC_STDOUT,
                             "orbitsweep[%d]: point %" PetscInt_FMT " (mu %g, sigma %g): continuing from period %"
                             PetscInt_FMT " of %s\n",
                             sw->rank, i, (double)sw->mu[i], (double)sw->sigma[i], d->done, path));
  }
  if (!exists) {
    PetscInt N, dim;
    PetscCall(FilamentGetBeads(*fil, &N, &dim));
    PetscCall(PointDataAlloc(d, N, dim, sw->periods, sw->strobe));
    PetscCall(FilamentInitialState(*fil, d->pos));
    PetscCall(Observe(*fil, d, 0, 0.0, d->pos));
    d->done = 0;
  }
  PetscFunctionReturn(0);
}

/* Writes point i's file as complete, or as failed with the message msg (then the integration error is reported). */
static PetscErrorCode PointFinish(Sweep sw, PetscInt i, Filament fil, PointData *d, const char *msg)
{
  char path[PETSC_MAX_PATH_LEN];

  PetscFunctionBeginUser;
  PetscCall(PointPath(sw, i, path, sizeof(path)));
  if (msg) {
    PetscCall(PetscFPrintf(PETSC_COMM_SELF, PETSC_STDERR,
                           "orbitsweep[%d]: point %" PetscInt_FMT " (mu %g, sigma %g) FAILED after %" PetscInt_FMT
                           " periods: %s\n",
                           sw->rank, i, (double)sw->mu[i], (double)sw->sigma[i], d->done, msg));
    PetscCall(PointWrite(path, sw, fil, d, "failed", msg));
  } else {
    PetscCall(PointWrite(path, sw, fil, d, "complete", ""));
    if (!sw->quiet)
      PetscCall(PetscFPrintf(PETSC_COMM_SELF, PETSC_STDOUT,
                             "orbitsweep[%d]: point %" PetscInt_FMT " (mu %g, sigma %g): %" PetscInt_FMT
                             " periods, %.1f s, %" PetscInt_FMT " steps -> %s\n",
                             sw->rank, i, (double)sw->mu[i], (double)sw->sigma[i], d->done, (double)d->wall, d->steps,
                             path));
  }
  PetscFunctionReturn(0);
}

/* Runs (or continues, or skips) point i. Integration failures are recorded in the point file, not fatal. */
static PetscErrorCode PointRun(Sweep sw, PetscInt i)
{
  char       path[PETSC_MAX_PATH_LEN];
  Filament   fil;
  Integrator in;
  PointData  d;
  PetscBool  need;

  PetscFunctionBeginUser;
  PetscCall(PointPrepare(sw, i, &fil, &d, &need));
  if (!need) PetscFunctionReturn(0);
  PetscCall(PointPath(sw, i, path, sizeof(path)));
  PetscCall(IntegratorCreate(fil, &in));
  /* the batches' Ensemble integrates in lab axes: so do the points alone */
  if (sw->batch > 1) PetscCall(IntegratorSetFrame(in, INTEGRATOR_FRAME_LAB));
  PetscCall(IntegratorSetFromOptions(in));
  PetscCall(IntegratorSetUp(in));
  {
    PetscErrorCode ierr;
    char          *msg = NULL;
    PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, NULL));
    ierr = PointIntegrate(sw, i, path, fil, in, &d);
    PetscCall(PetscPopErrorHandler());
    if (ierr) PetscCall(PetscErrorMessage(ierr, NULL, &msg));
    if (!ierr && d.done < sw->periods && IOInterrupted()) {
      const PetscInt done = d.done;
      PetscCall(PointDataFree(&d));
      PetscCall(IntegratorDestroy(&in));
      PetscCall(FilamentDestroy(&fil));
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_SIG,
              "interrupted by %s: point %" PetscInt_FMT " (mu %g, sigma %g) saved as partial at period %" PetscInt_FMT
              " of %" PetscInt_FMT " in %s; a rerun continues it",
              IOSignalName(IOInterrupted()), i, (double)sw->mu[i], (double)sw->sigma[i], done, sw->periods, path);
    }
    PetscCall(PointFinish(sw, i, fil, &d, ierr ? (msg ? msg : "integration failed") : NULL));
  }
  PetscCall(PointDataFree(&d));
  PetscCall(IntegratorDestroy(&in));
  PetscCall(FilamentDestroy(&fil));
  PetscFunctionReturn(0);
}

/* -sweep_batch: the points of one batch (consecutive points of one sigma) that still need work and have done the same
   number of periods are integrated as one Ensemble, snapshot interval by snapshot interval (each from the step
   -integ_dt0, as PointIntegrate). When the ensemble fails on an interval, every member does that interval alone (an
   ensemble of one, which is the Integrator's integration): the ones that fail alone are recorded as failed with their
   own diagnosis, the others go on together. A point's steps and RHS count are the ensemble's (each RHS evaluates every
   member), its wall time its share of the ensemble's. Members with different periods done run one by one. */
typedef struct {
  PetscInt  i;
  Filament  fil;
  PointData d;
} Member;

/* One snapshot interval of the points mem[0 .. na-1] as the ensemble *e, created for them when NULL and kept for the
   next intervals (as PointIntegrate keeps its Integrator); the ensemble's steps and RHS count are added up. */
static PetscErrorCode EnsembleStep(PetscInt na, Member *mem[], Ensemble *e, PetscReal t0, PetscReal t1,
                                   PetscReal R0[], PetscReal R1[], PetscInt *steps, PetscInt *rhs, char **msg)
{
  IntegratorStats a, b;
  PetscErrorCode  ierr;

  PetscFunctionBeginUser;
  if (!*e) {
    Filament *fil;
    PetscCall(PetscMalloc1(na, &fil));
    for (PetscInt k = 0; k < na; k++) fil[k] = mem[k]->fil;
    PetscCall(EnsembleCreate(na, fil, e)); /* copies the list */
    PetscCall(PetscFree(fil));
    PetscCall(EnsembleSetFromOptions(*e));
  }
  PetscCall(EnsembleGetStats(*e, &a));
  PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, NULL));
  ierr = EnsembleIntegrate(*e, t0, t1, R0, R1);
  PetscCall(PetscPopErrorHandler());
  *msg = NULL;
  if (ierr) PetscCall(PetscErrorMessage(ierr, NULL, msg));
  if (ierr && !*msg) *msg = (char *)"integration failed";
  PetscCall(EnsembleGetStats(*e, &b));
  *steps += b.steps - a.steps;
  *rhs += b.rhs - a.rhs;
  PetscFunctionReturn(0);
}

static PetscErrorCode BatchIntegrate(Sweep sw, PetscInt nm, Member mem[])
{
  const PetscInt m = sw->strobe, n = mem[0].d.N * mem[0].d.dim, done0 = mem[0].d.done;
  PetscReal      T, *R0, *R1, *Rb0, *Rb1;
  Member       **act;
  PetscInt       na = nm;
  PetscLogDouble ts, tlast, tnow;
  PetscReal     *wall0;
  PetscInt      *steps0, *rhs0, steps = 0, rhs = 0;
  Ensemble       ens = NULL;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetPeriod(mem[0].fil, &T));
  PetscCall(PetscMalloc6(nm * n, &R0, nm * n, &R1, nm, &act, nm, &wall0, nm, &steps0, nm, &rhs0));
  PetscCall(PetscMalloc2(n, &Rb0, n, &Rb1));
  for (PetscInt b = 0; b < nm; b++) {
    act[b] = &mem[b];
    PetscCall(PetscArraycpy(&R0[b * n], &mem[b].d.pos[done0 * n], n));
    wall0[b]  = mem[b].d.wall;
    steps0[b] = mem[b].d.steps;
    rhs0[b]   = mem[b].d.rhs;
  }
  PetscCall(PetscTime(&ts));
  tlast = ts;
  for (PetscInt k = done0 + 1; k <= sw->periods && na > 0; k++) {
    for (PetscInt s = 1; s <= m && na > 0; s++) {
      const PetscInt j = (k - 1) * m + s;
      char          *msg;
      PetscCall(EnsembleStep(na, act, &ens, (j - 1) * T / m, j * T / m, R0, R1, &steps, &rhs, &msg));
      if (msg) { /* each member does this interval alone; those that fail are done, the others go on together */
        PetscInt na2 = 0;
        PetscCall(EnsembleDestroy(&ens)); /* the survivors go on as a new ensemble */
        if (!sw->quiet)
          PetscCall(PetscFPrintf(PETSC_COMM_SELF, PETSC_STDERR,
                                 "orbitsweep[%d]: ensemble of %" PetscInt_FMT " points stopped in period %" PetscInt_FMT
                                 " (%s); its points do that interval alone\n",
                                 sw->rank, na, k, msg));
        for (PetscInt b = 0; b < na; b++) {
          char *msg1;
          PetscCall(PetscArraycpy(Rb0, &R0[b * n], n));
          Ensemble one = NULL;
          PetscCall(EnsembleStep(1, &act[b], &one, (j - 1) * T / m, j * T / m, Rb0, Rb1, &steps, &rhs, &msg1));
          PetscCall(EnsembleDestroy(&one));
          if (msg1) {
            PetscCall(PointFinish(sw, act[b]->i, act[b]->fil, &act[b]->d, msg1));
            continue;
          }
          act[na2] = act[b];
          PetscCall(PetscArraycpy(&R1[na2 * n], Rb1, n));
          na2++;
        }
        na = na2;
      }
      for (PetscInt b = 0; b < na; b++) PetscCall(Observe(act[b]->fil, &act[b]->d, j, j * T / m, &R1[b * n]));
      PetscCall(PetscArraycpy(R0, R1, na * n));
    }
    PetscCall(PetscTime(&tnow));
    for (PetscInt b = 0; b < na; b++) {
      Member *a = act[b];
      PetscCall(PetscArraycpy(&a->d.pos[k * n], &R1[b * n], n));
      a->d.done  = k;
      a->d.wall  = wall0[a - mem] + (tnow - ts) / na;
      a->d.steps = steps0[a - mem] + steps;
      a->d.rhs   = rhs0[a - mem] + rhs;
    }
    if (sw->progress && na)
      PetscCall(PetscFPrintf(PETSC_COMM_SELF, PETSC_STDERR,
                             "orbitsweep[%d]: ensemble of %" PetscInt_FMT " points (sigma %g, mu %g ..) period %"
                             PetscInt_FMT " of %" PetscInt_FMT ", %.1f s, remaining ~%.1f s\n",
                             sw->rank, na, (double)sw->sigma[act[0]->i], (double)sw->mu[act[0]->i], k, sw->periods,
                             tnow - ts, (tnow - ts) * (sw->periods - k) / (k - done0)));
    if ((tnow - tlast > sw->ckpt || IOInterrupted()) && k < sw->periods) { /* a signal: save and stop */
      for (PetscInt b = 0; b < na; b++) {
        char path[PETSC_MAX_PATH_LEN];
        PetscCall(PointPath(sw, act[b]->i, path, sizeof(path)));
        PetscCall(PointWrite(path, sw, act[b]->fil, &act[b]->d, "partial",
                             IOInterrupted() ? "interrupted" : "checkpoint"));
      }
      tlast = tnow;
      if (IOInterrupted()) break;
    }
  }
  for (PetscInt b = 0; b < na; b++) {
    if (act[b]->d.done < sw->periods) continue; /* interrupted: saved as partial above */
    PetscCall(PointFinish(sw, act[b]->i, act[b]->fil, &act[b]->d, NULL));
  }
  PetscCall(EnsembleDestroy(&ens));
  PetscCall(PetscFree6(R0, R1, act, wall0, steps0, rhs0));
  PetscCall(PetscFree2(Rb0, Rb1));
  PetscFunctionReturn(0);
}

/* Batch of the points first .. first + count - 1 (one sigma). */
static PetscErrorCode BatchRun(Sweep sw, PetscInt first, PetscInt count)
{
  Member   *mem;
  PetscInt  nm   = 0;
  PetscBool same = PETSC_TRUE;

  PetscFunctionBeginUser;
  PetscCall(PetscCalloc1(count, &mem));
  for (PetscInt i = first; i < first + count; i++) {
    PetscBool      need;
    PetscErrorCode ierr = PointPrepare(sw, i, &mem[nm].fil, &mem[nm].d, &need);
    if (ierr) { /* a point file this run cannot continue (a user error that ends the program) */
      for (PetscInt b = 0; b < nm; b++) {
        PetscCall(PointDataFree(&mem[b].d));
        PetscCall(FilamentDestroy(&mem[b].fil));
      }
      PetscCall(PetscFree(mem));
      PetscCall(ierr); /* reported already */
    }
    if (!need) continue;
    mem[nm].i = i;
    same      = (PetscBool)(same && mem[nm].d.done == mem[0].d.done);
    nm++;
  }
  if (same && nm) PetscCall(BatchIntegrate(sw, nm, mem));
  else
    for (PetscInt b = 0; b < nm && !IOInterrupted(); b++) PetscCall(BatchIntegrate(sw, 1, &mem[b]));
  for (PetscInt b = 0; b < nm; b++) {
    PetscCall(PointDataFree(&mem[b].d));
    PetscCall(FilamentDestroy(&mem[b].fil));
  }
  PetscCall(PetscFree(mem));
  PetscCheck(!IOInterrupted(), PETSC_COMM_SELF, PETSC_ERR_SIG,
             "interrupted by %s: the points of the batch from point %" PetscInt_FMT
             " saved as partial; a rerun continues them",
             IOSignalName(IOInterrupted()), first);
  PetscFunctionReturn(0);
}

typedef struct {
  Sweep                   sw;
  const PetscReal *const *col;
  const char *const      *names;
  PetscInt                ncol;
  const char             *pnames;
} SummaryCtx;

static PetscErrorCode SummaryWriteContent(IOFile f, void *ctx)
{
  const SummaryCtx *c = (const SummaryCtx *)ctx;
  Filament          fil;
  Model             md;

  PetscFunctionBeginUser;
  for (PetscInt k = 0; k < c->ncol; k++)
    PetscCall(IOWriteTable(f, "/sweep", c->names[k], c->sw->npts, 1, 1, c->col[k]));
  PetscCall(PointFilament(c->sw, 0, &fil));
  PetscCall(ModelGet(fil, &md));
  PetscCall(IOWriteFilament(f, "/sweep", fil));
  PetscCall(IOWriteAttributeReal(f, "/sweep", "init_perturb", md.perturb));
  PetscCall(IOWriteAttributeInt(f, "/sweep", "init_perturb_mode", md.perturb_mode));
  PetscCall(FilamentDestroy(&fil));
  PetscCall(IOWriteAttributeString(f, "/sweep", "note",
                                   "mu and sigma attributes are those of point 0; per-point values are the mu and "
                                   "sigma tables"));
  PetscCall(IOWriteAttributeString(f, "/sweep", "phase_names", c->pnames));
  PetscCall(IOWriteAttributeString(f, "/sweep", "status_names", "complete,partial,failed,missing"));
  PetscCall(IOWriteAttributeInt(f, "/sweep", "points", c->sw->npts));
  PetscCall(IOWriteAttributeInt(f, "/sweep", "n_mu", c->sw->nmu));
  PetscCall(IOWriteAttributeInt(f, "/sweep", "n_sigma", c->sw->nsigma));
  PetscCall(IOWriteAttributeInt(f, "/sweep", "periods_requested", c->sw->periods));
  PetscCall(IOWriteAttributeInt(f, "/sweep", "strobe", c->sw->strobe));
  PetscCall(IOWriteAttributeString(f, "/sweep", "integrator", c->sw->integ));
  PetscCall(IOWriteAttributeString(f, "/sweep", "point_dir", c->sw->dir));
  PetscCall(IOWriteAttributeInt(f, "/sweep", "ranks", c->sw->size));
  PetscCall(PhaseWriteAttributes(c->sw->phase, f, "/sweep"));
  PetscFunctionReturn(0);
}

/* Rank 0: reads every point file, classifies it with this run's -phase_ options, writes the summary and a table;
   *nbad counts the failed and missing points. */
static PetscErrorCode Assemble(Sweep sw, PetscInt *nbad)
{
  enum { C_MU, C_SIGMA, C_PHASE, C_PERIOD, C_STATUS, C_PERIODS, C_AMP, C_AMPMAX, C_RET1, C_RET2, C_BETWEEN,
         C_MIRROR, C_CPLX, C_DISP, C_ROT, C_SWIM, C_WALL, C_NCOL };
  const char *names[C_NCOL] = {"mu", "sigma", "phase", "period", "status", "periods", "amplitude", "amplitude_max",
                               "return_error_1", "return_error_2", "between_error", "mirror_error", "complex_periods",
                               "displacement_per_period", "rotation_per_period", "swimming", "wall_time"};
  PetscReal  *col[C_NCOL];
  Filament    fil;
  const char *stname[] = {"complete", "partial", "failed", "missing"};
  char        path[PETSC_MAX_PATH_LEN], pnames[256] = "", summary[PETSC_MAX_PATH_LEN + 64];
  PetscInt    count[PHASE_FAILED + 2];

  PetscFunctionBeginUser;
  PetscCall(PetscArrayzero(count, PHASE_FAILED + 2));
  for (PetscInt c = 0; c < C_NCOL; c++) PetscCall(PetscCalloc1(sw->npts, &col[c]));
  if (!sw->quiet)
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "%-5s %-12s %-8s %-18s %-3s %-8s %-7s %-10s %-10s %-10s %-10s %-5s %-10s %-10s\n", "point",
                          "mu", "sigma", "phase", "p", "status", "periods", "|kappa|", "ret p=1", "ret p=2", "between",
                          "cplx", "disp/T", "rot/T"));
  for (PetscInt i = 0; i < sw->npts; i++) {
    PetscBool   exists;
    PointData   d;
    PhaseResult r;
    PetscInt    st;

    PetscCall(PetscMemzero(&r, sizeof(r)));
    PetscCall(PetscMemzero(&d, sizeof(d)));
    PetscCall(PointPath(sw, i, path, sizeof(path)));
    PetscCall(PointFilament(sw, i, &fil));
    PetscCall(PetscTestFile(path, 'r', &exists));
    col[C_MU][i]    = sw->mu[i];
    col[C_SIGMA][i] = sw->sigma[i];
    if (!exists) {
      st      = 3;
      r.phase = PHASE_FAILED;
    } else {
      PetscCall(PointRead(path, sw, fil, 0, &d));
      st = !strcmp(d.status, "complete") ? 0 : (!strcmp(d.status, "partial") ? 1 : 2);
      if (d.done >= 2) PetscCall(PhaseClassify(sw->phase, d.done, sw->strobe, d.nc, d.kappa, d.cen, d.ang, &r));
      else r.phase = PHASE_UNSETTLED;      /* a checkpoint before period 2: too early to tell */
      if (st == 2) r.phase = PHASE_FAILED; /* the classification of a failed run's part is kept in its point file */
      col[C_PERIODS][i] = d.done;
      col[C_WALL][i]    = d.wall;
      PetscCall(PointDataFree(&d));
    }
    PetscCall(FilamentDestroy(&fil));
    col[C_PHASE][i]   = r.phase;
    col[C_PERIOD][i]  = r.period;
    col[C_STATUS][i]  = st;
    col[C_AMP][i]     = r.amplitude;
    col[C_AMPMAX][i]  = r.amplitude_max;
    col[C_RET1][i]    = r.ret[0];
    col[C_RET2][i]    = r.ret[1];
    col[C_BETWEEN][i] = r.between;
    col[C_MIRROR][i]  = r.mirror;
    col[C_CPLX][i]    = r.complex_periods;
    col[C_DISP][i]    = r.displacement;
    col[C_ROT][i]     = r.rotation;
    col[C_SWIM][i]    = r.swimming;
    count[st == 3 ? PHASE_FAILED + 1 : r.phase]++;
    if (!sw->quiet)
      PetscCall(PetscPrintf(PETSC_COMM_SELF,
                            "%-5" PetscInt_FMT " %-12.6g %-8.4g %-18s %-3" PetscInt_FMT " %-8s %-7" PetscInt_FMT
                            " %-10.4g %-10.3e %-10.3e %-10.3e %-5" PetscInt_FMT " %-10.3e %-10.3e\n",
                            i, (double)sw->mu[i], (double)sw->sigma[i], st == 3 ? "missing" : PhaseTypes[r.phase],
                            r.period, stname[st], (PetscInt)col[C_PERIODS][i], (double)r.amplitude, (double)r.ret[0],
                            (double)r.ret[1], (double)r.between, r.complex_periods, (double)r.displacement,
                            (double)r.rotation));
  }
  for (PetscInt p = 0; p <= PHASE_FAILED; p++) {
    PetscCall(PetscStrlcat(pnames, PhaseTypes[p], sizeof(pnames)));
    if (p < PHASE_FAILED) PetscCall(PetscStrlcat(pnames, ",", sizeof(pnames)));
  }
  {
    SummaryCtx c = {sw, (const PetscReal *const *)col, names, C_NCOL, pnames};
    char       written[PETSC_MAX_PATH_LEN + 64];
    PetscBool  fell;
    PetscCall(IOWriteFile("-sweep_o", sw->summary, SummaryWriteContent, &c, written, sizeof(written), &fell));
    if (fell) sw->fallback = PETSC_TRUE;
    PetscCall(PetscStrncpy(summary, written, sizeof(summary)));
  }
  if (!sw->quiet) {
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "Phases:"));
    for (PetscInt p = 0; p <= PHASE_FAILED + 1; p++)
      if (count[p])
        PetscCall(PetscPrintf(PETSC_COMM_SELF, " %s %" PetscInt_FMT, p <= PHASE_FAILED ? PhaseTypes[p] : "missing",
                              count[p]));
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "\nWrote %s (%" PetscInt_FMT " points)\n", summary, sw->npts));
  }
  for (PetscInt c = 0; c < C_NCOL; c++) PetscCall(PetscFree(col[c]));
  *nbad = count[PHASE_FAILED] + count[PHASE_FAILED + 1];
  if (*nbad && !sw->quiet)
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "%" PetscInt_FMT " points failed or missing (exit code 3); rerun with -sweep_retry_failed "
                          "to run failed ones again\n",
                          *nbad));
  PetscFunctionReturn(0);
}

/* -sweep_<name>_range lo,hi,n: checks the three values and gives the count n */
static PetscErrorCode RangeCheck(const char *opt, const PetscReal v[3], PetscInt nv, PetscInt *n)
{
  PetscFunctionBeginUser;
  PetscCheck(nv == 3, PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG, "%s: expected three values lo,hi,n (got %" PetscInt_FMT ")",
             opt, nv);
  PetscCheck(v[2] >= 2 && v[2] <= SWEEP_MAX && v[2] == PetscFloorReal(v[2]), PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "%s %g,%g,%g: the count n must be an integer in [2, %d]", opt, (double)v[0], (double)v[1], (double)v[2],
             SWEEP_MAX);
  PetscCheck(v[0] > 0 && v[1] > v[0] && PetscIsNormalReal(v[1]), PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "%s %g,%g,%g: need 0 < lo < hi", opt, (double)v[0], (double)v[1], (double)v[2]);
  *n = (PetscInt)v[2];
  PetscFunctionReturn(0);
}

/* the n values of a range lo,hi,n, logarithmically or linearly spaced, with both ends exact */
static PetscErrorCode RangeValues(const PetscReal v[3], PetscInt n, PetscBool logspace, PetscReal x[])
{
  PetscFunctionBeginUser;
  for (PetscInt k = 0; k < n; k++) {
    const PetscReal s = (PetscReal)k / (n - 1);
    x[k] = logspace ? PetscExpReal((1 - s) * PetscLogReal(v[0]) + s * PetscLogReal(v[1])) : (1 - s) * v[0] + s * v[1];
  }
  x[0]     = v[0];
  x[n - 1] = v[1];
  PetscFunctionReturn(0);
}

/* -sweep_<name> values or -sweep_<name>_range lo,hi,n for axis k (0: mu, 1: sigma), checked; the values are made by
   AxisValues */
static PetscErrorCode ParseAxis(PetscOptionItems *PetscOptionsObject, Sweep sw, PetscInt k, const char *name,
                                PetscBool logspace)
{
  char      opt[64], ropt[64], desc[128];
  PetscReal r[3] = {0, 0, 0};
  PetscInt  nv = SWEEP_MAX, nr = 3;
  PetscBool set, rset;

  PetscFunctionBeginUser;
  PetscCall(PetscArrayzero(sw->axis[k], SWEEP_MAX)); /* -help prints the first value as the default */
  PetscCall(PetscSNPrintf(opt, sizeof(opt), "-sweep_%s", name));
  PetscCall(PetscSNPrintf(ropt, sizeof(ropt), "-sweep_%s_range", name));
  PetscCall(PetscSNPrintf(desc, sizeof(desc), "Values of %s (comma-separated, each > 0)", name));
  PetscCall(OFOptionsRealArray(opt, desc, "", sw->axis[k], &nv, &set));
  PetscCall(PetscSNPrintf(desc, sizeof(desc), "lo,hi,n: n values of %s from lo to hi, %s spaced", name,
                          logspace ? "logarithmically" : "linearly"));
  PetscCall(OFOptionsRealArray(ropt, desc, "", r, &nr, &rset));
  sw->naxis[k]      = 0;
  sw->axis_range[k] = PETSC_FALSE;
  PetscCheck(!(set && rset), PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP, "%s and %s: give one of them", opt, ropt);
  if (rset) {
    PetscCall(RangeCheck(ropt, r, nr, &sw->naxis[k]));
    PetscCall(PetscArraycpy(sw->range[k], r, 3));
    sw->axis_range[k] = PETSC_TRUE;
  } else if (set) {
    PetscCheck(nv >= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG, "%s: give at least one value", opt);
    for (PetscInt j = 0; j < nv; j++)
      PetscCheck(sw->axis[k][j] > 0 && PetscIsNormalReal(sw->axis[k][j]), PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
                 "%s: value %g must be a finite number > 0", opt, (double)sw->axis[k][j]);
    sw->naxis[k] = nv;
  }
  PetscFunctionReturn(0);
}

/* the values of axis k, in a new array of sw->naxis[k] (mu logarithmically spaced for a range, sigma linearly) */
static PetscErrorCode AxisValues(Sweep sw, PetscInt k, PetscReal **x)
{
  PetscFunctionBeginUser;
  PetscCall(PetscMalloc1(sw->naxis[k], x));
  if (sw->axis_range[k]) PetscCall(RangeValues(sw->range[k], sw->naxis[k], k == 0 ? PETSC_TRUE : PETSC_FALSE, *x));
  else PetscCall(PetscArraycpy(*x, sw->axis[k], sw->naxis[k]));
  PetscFunctionReturn(0);
}

static PetscErrorCode MakeDir(const char *dir)
{
  char p[PETSC_MAX_PATH_LEN];

  PetscFunctionBeginUser;
  PetscCall(PetscStrncpy(p, dir, sizeof(p)));
  for (char *c = p + 1; *c; c++)
    if (*c == '/') {
      *c = '\0';
      PetscCheck(mkdir(p, 0777) == 0 || errno == EEXIST, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN,
                 "-sweep_dir %s: cannot create %s (%s)", dir, p, strerror(errno));
      *c = '/';
    }
  PetscCheck(mkdir(p, 0777) == 0 || errno == EEXIST, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN,
             "-sweep_dir %s: cannot create it (%s)", dir, strerror(errno));
  PetscFunctionReturn(0);
}

/* One GPU per rank: CUDA_VISIBLE_DEVICES becomes the (local rank mod count)-th entry of its list (or the local rank),
   before the first CUDA call of this process. */
static PetscErrorCode SelectDevice(MPI_Comm comm)
{
  MPI_Comm    node;
  PetscMPIInt lrank;
  const char *env = getenv("CUDA_VISIBLE_DEVICES");
  char        list[256], pick[64];

  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node));
  PetscCallMPI(MPI_Comm_rank(node, &lrank));
  PetscCallMPI(MPI_Comm_free(&node));
  if (env && env[0]) {
    PetscInt cnt = 1, k = 0;
    char    *tok, *save = NULL;
    PetscCall(PetscStrncpy(list, env, sizeof(list)));
    for (const char *c = list; *c; c++) cnt += *c == ',';
    for (tok = strtok_r(list, ",", &save); tok; tok = strtok_r(NULL, ",", &save), k++)
      if (k == lrank % cnt) PetscCall(PetscStrncpy(pick, tok, sizeof(pick)));
  } else PetscCall(PetscSNPrintf(pick, sizeof(pick), "%d", (int)lrank));
  PetscCheck(setenv("CUDA_VISIBLE_DEVICES", pick, 1) == 0, PETSC_COMM_SELF, PETSC_ERR_SYS,
             "-sweep_device_per_rank: cannot set CUDA_VISIBLE_DEVICES");
  PetscFunctionReturn(0);
}

PetscErrorCode SweepCreate(MPI_Comm comm, Sweep *sweep)
{
  Sweep sw;

  PetscFunctionBeginUser;
  PetscCall(PetscCalloc1(1, &sw));
  sw->comm = comm;
  PetscCallMPI(MPI_Comm_rank(comm, &sw->rank));
  PetscCallMPI(MPI_Comm_size(comm, &sw->size));
  sw->periods  = 20;
  sw->strobe   = 4;
  sw->ckpt     = 300;
  sw->progress = PETSC_FALSE;
  sw->batch    = 1;
  PetscCall(PhaseCreate(PETSC_COMM_SELF, &sw->phase)); /* the classifier, whose -phase_ options the sweep reads */
  *sweep = sw;
  PetscFunctionReturn(0);
}

/* Reads the options: the axes' values are checked as they are read, the other options together in SweepSetUp.
   -progress and -quiet have no -sweep_ prefix: they are the program's report options, as in orbitevolve. */
PetscErrorCode SweepSetFromOptions(Sweep sw)
{
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsHasHelp(NULL, &sw->help));
  for (PetscInt k = 0; k < 2; k++) {
    PetscBool has;
    PetscCall(PetscOptionsHasName(NULL, NULL, k ? "-sigma" : "-mu", &has));
    PetscCheck(!has, sw->comm, PETSC_ERR_ARG_WRONG,
               "%s: orbitsweep sets mu and sigma per point; give them with -sweep_mu/-sweep_mu_range and "
               "-sweep_sigma/-sweep_sigma_range, or -sweep_points mu1,sigma1,...",
               k ? "-sigma" : "-mu");
  }
  PetscCall(PetscArrayzero(sw->pts, 2 * SWEEP_MAX));
  sw->npt = 2 * SWEEP_MAX;
  PetscOptionsBegin(sw->comm, NULL, "orbitsweep", "");
  PetscCall(OFOptionsCall(ParseAxis(PetscOptionsObject, sw, 0, "mu", PETSC_TRUE)));
  PetscCall(OFOptionsCall(ParseAxis(PetscOptionsObject, sw, 1, "sigma", PETSC_FALSE)));
  PetscCall(OFOptionsRealArray("-sweep_points", "Points mu1,sigma1,mu2,sigma2,... (instead of a grid)", "", sw->pts,
                               &sw->npt, &sw->ptset));
  PetscCall(OFOptionsInt("-sweep_periods", "Forcing periods per point (>= 3)", "", sw->periods, &sw->periods, NULL));
  PetscCall(OFOptionsInt("-sweep_strobe",
                         "Snapshots per period (>= 1; > 1 lets the classifier compare in-between shapes)", "",
                         sw->strobe, &sw->strobe, NULL));
  PetscCall(OFOptionsString("-sweep_dir",
                            "Directory of the point files (created if missing; reused points are skipped or continued)",
                            "", sw->dir, sw->dir, sizeof(sw->dir), NULL));
  PetscCall(OFOptionsString("-sweep_o", "Summary file (default <sweep_dir>/summary.h5; replaced at every run)", "",
                            sw->summary, sw->summary, sizeof(sw->summary), NULL));
  PetscCall(OFOptionsReal("-sweep_checkpoint_interval",
                          "Rewrite a running point's file at most every this many wall seconds (> 0)", "", sw->ckpt,
                          &sw->ckpt, NULL));
  PetscCall(OFOptionsInt("-sweep_batch",
                         "Integrate up to this many consecutive points of one sigma together, as one ensemble (one "
                         "step size, per-point error control; with -mobility_type cuda one kernel launch per "
                         "right-hand side), in [1, 1024]",
                         "", sw->batch, &sw->batch, NULL));
  PetscCall(PetscOptionsBool("-sweep_assemble",
                             "Integrate nothing: classify the existing point files and write the summary", "",
                             sw->assemble, &sw->assemble, NULL));
  PetscCall(PetscOptionsBool("-sweep_retry_failed",
                             "Run points whose file records a failed integration again from the start", "",
                             sw->retry_failed, &sw->retry_failed, NULL));
  PetscCall(PetscOptionsBool("-sweep_device_per_rank",
                             "Set CUDA_VISIBLE_DEVICES to one device per rank of a node (with -mobility_type cuda)",
                             "", sw->devsel, &sw->devsel, NULL));
  PetscCall(PetscOptionsBool("-progress", "Progress lines on stderr (point, period k of n, elapsed)", "",
                             sw->progress, &sw->progress, NULL));
  PetscCall(PetscOptionsBool("-quiet", "No per-point lines and no summary table on stdout", "", sw->quiet, &sw->quiet,
                             NULL));
  PetscOptionsEnd();
  PetscCall(PhaseSetFromOptions(sw->phase));
  PetscFunctionReturn(0);
}

/* The options checked together, then the point list they give (mu varies fastest on a grid): no point twice; the
   summary's default name. */
static PetscErrorCode SetUpPoints(Sweep sw)
{
  PetscFunctionBeginUser;
  PetscCheck(sw->periods >= 3, sw->comm, PETSC_ERR_ARG_OUTOFRANGE, "-sweep_periods %" PetscInt_FMT ": must be >= 3",
             sw->periods);
  PetscCheck(sw->strobe >= 1, sw->comm, PETSC_ERR_ARG_OUTOFRANGE, "-sweep_strobe %" PetscInt_FMT ": must be >= 1",
             sw->strobe);
  PetscCheck((long long)sw->periods * sw->strobe < PETSC_MAX_INT, sw->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-sweep_periods %" PetscInt_FMT " -sweep_strobe %" PetscInt_FMT
             ": %lld snapshots, more than the %d a point can count",
             sw->periods, sw->strobe, (long long)sw->periods * sw->strobe, (int)PETSC_MAX_INT - 1);
  PetscCheck(sw->batch >= 1 && sw->batch <= 1024, sw->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-sweep_batch %" PetscInt_FMT ": must be in [1, 1024]", sw->batch);
  PetscCheck(sw->ckpt > 0, sw->comm, PETSC_ERR_ARG_OUTOFRANGE, "-sweep_checkpoint_interval %g: must be > 0",
             (double)sw->ckpt);
  PetscCheck(sw->dir[0], sw->comm, PETSC_ERR_ARG_WRONG,
             "-sweep_dir: a directory for the point files is required (e.g. -sweep_dir sweep.d)");
  sw->nmu    = sw->naxis[0];
  sw->nsigma = sw->naxis[1];
  if (sw->ptset) {
    const PetscReal *pts = sw->pts;
    PetscCheck(!sw->nmu && !sw->nsigma, sw->comm, PETSC_ERR_ARG_INCOMP,
               "-sweep_points: give either a point list or a grid (-sweep_mu*/-sweep_sigma*), not both");
    PetscCheck(sw->npt >= 2 && sw->npt % 2 == 0, sw->comm, PETSC_ERR_ARG_WRONG,
               "-sweep_points: expected pairs mu,sigma (got %" PetscInt_FMT " values)", sw->npt);
    sw->npts = sw->npt / 2;
    PetscCall(PetscMalloc2(sw->npts, &sw->mu, sw->npts, &sw->sigma));
    for (PetscInt i = 0; i < sw->npts; i++) {
      PetscCheck(pts[2 * i] > 0 && pts[2 * i + 1] > 0 && PetscIsNormalReal(pts[2 * i]) &&
                   PetscIsNormalReal(pts[2 * i + 1]),
                 sw->comm, PETSC_ERR_ARG_OUTOFRANGE,
                 "-sweep_points: point %" PetscInt_FMT " (mu %g, sigma %g): mu and sigma must be finite numbers > 0", i,
                 (double)pts[2 * i], (double)pts[2 * i + 1]);
      sw->mu[i]    = pts[2 * i];
      sw->sigma[i] = pts[2 * i + 1];
    }
    sw->nmu = sw->nsigma = 0;
  } else {
    PetscReal *mus, *sigmas;
    PetscCheck(sw->nmu && sw->nsigma, sw->comm, PETSC_ERR_ARG_WRONG,
               "orbitsweep needs points: -sweep_mu (or -sweep_mu_range) and -sweep_sigma (or -sweep_sigma_range), or "
               "-sweep_points");
    PetscCheck(sw->nmu * sw->nsigma <= SWEEP_MAX, sw->comm, PETSC_ERR_ARG_OUTOFRANGE,
               "-sweep_mu x -sweep_sigma: %" PetscInt_FMT " points, at most %d", sw->nmu * sw->nsigma, SWEEP_MAX);
    sw->npts = sw->nmu * sw->nsigma;
    PetscCall(PetscMalloc2(sw->npts, &sw->mu, sw->npts, &sw->sigma));
    PetscCall(AxisValues(sw, 0, &mus));
    PetscCall(AxisValues(sw, 1, &sigmas));
    for (PetscInt is = 0; is < sw->nsigma; is++)
      for (PetscInt im = 0; im < sw->nmu; im++) {
        sw->mu[is * sw->nmu + im]    = mus[im];
        sw->sigma[is * sw->nmu + im] = sigmas[is];
      }
    PetscCall(PetscFree(mus));
    PetscCall(PetscFree(sigmas));
  }
  for (PetscInt i = 0; i < sw->npts; i++) /* one file per point: two points with one name would share it */
    for (PetscInt k = 0; k < i; k++) {
      char a[PETSC_MAX_PATH_LEN], b[PETSC_MAX_PATH_LEN];
      PetscCall(PointPath(sw, i, a, sizeof(a)));
      PetscCall(PointPath(sw, k, b, sizeof(b)));
      PetscCheck(strcmp(a, b), sw->comm, PETSC_ERR_ARG_WRONG,
                 "points %" PetscInt_FMT " and %" PetscInt_FMT
                 " (mu %.10g, sigma %.10g) are the same point (to 10 digits): give each point once",
                 k, i, (double)sw->mu[i], (double)sw->sigma[i]);
    }
  if (!sw->summary[0]) PetscCall(PetscSNPrintf(sw->summary, sizeof(sw->summary), "%s/summary.h5", sw->dir));
  PetscFunctionReturn(0);
}

/* The point list; the device of this rank (-sweep_device_per_rank); the model and integrator options checked once,
   on every rank, before any work, and the integrator's description (part of every point's signature); rank 0 makes
   the point directory and checks that it and the summary's take files. Under -help: the model's and the
   integrator's options listed, nothing else. */
/* The body of SweepSetUp. Point 0's model (fil, in, and with -sweep_batch an ensemble of it, whose options are so
   checked before any work) is the caller's to destroy, also after an error: a bad model, integrator or ensemble
   option is a user error that ends the program, and -malloc_dump then lists nothing. */
static PetscErrorCode SetUpModel(Sweep sw, Filament *pfil, Integrator *pin, Ensemble *pens)
{
  Filament   fil;
  Integrator in;

  PetscFunctionBeginUser;
  if (!sw->help) PetscCall(SetUpPoints(sw));
  if (sw->devsel) PetscCall(SelectDevice(sw->comm));
  if (sw->help) {
    PetscCall(FilamentCreate(PETSC_COMM_SELF, pfil));
    PetscCall(FilamentSetFromOptions(*pfil));
  } else PetscCall(PointFilament(sw, 0, pfil));
  fil = *pfil;
  PetscCall(FilamentGetBeads(fil, &sw->N, &sw->dim));
  PetscCall(IntegratorCreate(fil, pin));
  in = *pin;
  if (sw->batch > 1) PetscCall(IntegratorSetFrame(in, INTEGRATOR_FRAME_LAB));
  PetscCall(IntegratorSetFromOptions(in));
  PetscCall(IntegratorSetUp(in));
  PetscCall(IntegratorGetDescription(in, sw->integ, sizeof(sw->integ)));
  if (sw->batch > 1) { /* part of every point's signature: a batch's points share their steps */
    size_t len;
    PetscCall(PetscStrlen(sw->integ, &len));
    PetscCall(PetscSNPrintf(sw->integ + len, sizeof(sw->integ) - len,
                            ", in ensembles of up to %" PetscInt_FMT " points", sw->batch));
  }
  if (!sw->help && !sw->rank) { /* before any work: the directory takes files, and so does the summary's */
    char path[PETSC_MAX_PATH_LEN];
    PetscCall(MakeDir(sw->dir));
    PetscCall(PointPath(sw, 0, path, sizeof(path)));
    PetscCall(IOCheckOutput("-sweep_dir", path, PETSC_TRUE));
    /* a rerun rewrites its summary, but no other file: a -sweep_o that names an orbit or a run is kept */
    if (access(sw->summary, F_OK) == 0) {
      PetscBool summary;
      PetscCall(IOFileHasObject(sw->summary, "/sweep", &summary));
      PetscCheck(summary, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN,
                 "-sweep_o %s: the file exists and is not an orbitsweep summary (no /sweep): remove it or name another"
                 " file", sw->summary);
    }
    PetscCall(IOCheckOutput("-sweep_o", sw->summary, PETSC_TRUE));
  }
  if (sw->batch > 1 && !sw->help) {
    PetscCall(EnsembleCreate(1, pfil, pens));
    PetscCall(EnsembleSetFromOptions(*pens));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode SweepSetUp(Sweep sw)
{
  Filament       fil = NULL;
  Integrator     in  = NULL;
  Ensemble       ens = NULL;
  PetscErrorCode ierr;

  PetscFunctionBeginUser;
  if (sw->setupcalled) PetscFunctionReturn(0);
  ierr = SetUpModel(sw, &fil, &in, &ens);
  PetscCall(EnsembleDestroy(&ens));
  PetscCall(IntegratorDestroy(&in));
  PetscCall(FilamentDestroy(&fil));
  PetscCall(ierr); /* reported already */
  sw->setupcalled = PETSC_TRUE;
  PetscFunctionReturn(0);
}

PetscErrorCode SweepView(Sweep sw, PetscViewer v)
{
  PetscFunctionBeginUser;
  PetscCall(PetscViewerASCIIPrintf(v,
                                   "orbitsweep: %" PetscInt_FMT " points (%s), N = %" PetscInt_FMT
                                   ", dim = %" PetscInt_FMT ", %" PetscInt_FMT " periods x %" PetscInt_FMT
                                   " snapshots, %d ranks, integrator %s, -> %s\n",
                                   sw->npts, sw->nmu ? "grid" : "list", sw->N, sw->dim, sw->periods, sw->strobe,
                                   sw->size, sw->integ, sw->dir));
  PetscCall(PhaseView(sw->phase, v));
  PetscFunctionReturn(0);
}

PetscErrorCode SweepRun(Sweep sw)
{
  PetscFunctionBeginUser;
  PetscCheck(!sw->help, sw->comm, PETSC_ERR_ARG_WRONGSTATE, "SweepRun: under -help the sweep only lists its options");
  PetscCall(SweepSetUp(sw));
  sw->nbad = 0;
  PetscCall(IOInstallSignalHandlers()); /* a point stops at its next period end, saved as partial */
  PetscCallMPI(MPI_Barrier(sw->comm));
  if (!sw->assemble && sw->batch == 1)
    for (PetscInt i = sw->rank; i < sw->npts; i += sw->size) PetscCall(PointRun(sw, i));
  else if (!sw->assemble) /* batches of consecutive points of one sigma; batch k on rank k mod size, as points are */
    for (PetscInt i = 0, k = 0; i < sw->npts; k++) {
      PetscInt c = 1;
      while (c < sw->batch && i + c < sw->npts && sw->sigma[i + c] == sw->sigma[i]) c++;
      if (k % sw->size == sw->rank) PetscCall(BatchRun(sw, i, c));
      i += c;
    }
  PetscCallMPI(MPI_Barrier(sw->comm));
  if (!sw->rank) PetscCall(Assemble(sw, &sw->nbad));
  PetscFunctionReturn(0);
}

PetscErrorCode SweepGetQuiet(Sweep sw, PetscBool *quiet)
{
  PetscFunctionBeginUser;
  *quiet = sw->quiet;
  PetscFunctionReturn(0);
}

PetscErrorCode SweepGetFailedCount(Sweep sw, PetscInt *nbad)
{
  PetscFunctionBeginUser;
  *nbad = sw->nbad;
  PetscFunctionReturn(0);
}

PetscErrorCode SweepGetWroteFallback(Sweep sw, PetscBool *fallback)
{
  PetscFunctionBeginUser;
  *fallback = sw->fallback;
  PetscFunctionReturn(0);
}

PetscErrorCode SweepDestroy(Sweep *sweep)
{
  Sweep sw = *sweep;

  PetscFunctionBeginUser;
  if (!sw) PetscFunctionReturn(0);
  PetscCall(PetscFree2(sw->mu, sw->sigma));
  PetscCall(PhaseDestroy(&sw->phase));
  PetscCall(PetscFree(*sweep));
  PetscFunctionReturn(0);
}

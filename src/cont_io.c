/* The continuation's files: the output path, the branch file rewritten at every point, the restart from a point of a
   branch file (-cont_restart) and the branch files of earlier runs (-cont_known). */
#include <private/continuationimpl.h>
#include <errno.h>
#include <stdlib.h>

PetscErrorCode ContinuationSetOutput(Continuation c, const char *path)
{
  PetscFunctionBeginUser;
  PetscCall(PetscStrncpy(c->out, path ? path : "", sizeof(c->out)));
  c->out_fallback = PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode ContinuationGetOutput(Continuation c, const char **path, PetscBool *fallback)
{
  PetscFunctionBeginUser;
  if (path) *path = c->out;
  if (fallback) *fallback = c->out_fallback;
  PetscFunctionReturn(0);
}

static PetscErrorCode WriteBranch(IOFile f, void *ctx)
{
  PetscFunctionBeginUser;
  PetscCall(ContinuationWrite((Continuation)ctx, f));
  PetscFunctionReturn(0);
}

PetscErrorCode ContAppendPoint(Continuation c, const ContinuationPoint *pt, const PetscReal y[], const PetscReal t[],
                               const PetscReal v[])
{
  const PetscInt m = c->m;

  PetscFunctionBeginUser;
  if (c->npts == c->cap) {
    ContinuationPoint *p2;
    PetscReal         *x2, *t2, *v2;
    PetscInt           cap = PetscMax(2 * c->cap, 32);
    PetscCall(PetscMalloc4(cap, &p2, cap * m, &x2, cap * (m + 1), &t2, cap * m, &v2));
    if (c->npts) {
      PetscCall(PetscArraycpy(p2, c->pts, c->npts));
      PetscCall(PetscArraycpy(x2, c->pts_x, c->npts * m));
      PetscCall(PetscArraycpy(t2, c->pts_tangent, c->npts * (m + 1)));
      PetscCall(PetscArraycpy(v2, c->pts_vector, c->npts * m));
    }
    PetscCall(PetscFree4(c->pts, c->pts_x, c->pts_tangent, c->pts_vector));
    c->pts = p2, c->pts_x = x2, c->pts_tangent = t2, c->pts_vector = v2, c->cap = cap;
  }
  c->pts[c->npts] = *pt;
  PetscCall(PetscArraycpy(&c->pts_x[c->npts * m], y, m));
  PetscCall(PetscArraycpy(&c->pts_tangent[c->npts * (m + 1)], t, m + 1));
  if (v) PetscCall(PetscArraycpy(&c->pts_vector[c->npts * m], v, m));
  else PetscCall(PetscArrayzero(&c->pts_vector[c->npts * m], m));
  c->npts++;
  if (c->monitor || pt->type != CONT_POINT_REGULAR) {
    PetscReal lead = pt->nmult ? PetscHypotReal(pt->mult[0], pt->mult[1]) : -1;
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "  cont %3" PetscInt_FMT "  branch %" PetscInt_FMT " (p %" PetscInt_FMT
                          ")  mu %.6e  kappa rms %.4e max %.4e  Newton %" PetscInt_FMT
                          "  ds %.3e  unstable %" PetscInt_FMT "  |m|max %.6f  turn %+.1e%s%s\n",
                          c->npts - 1, pt->branch, pt->period, (double)pt->mu, (double)pt->kappa_rms,
                          (double)pt->kappa_max, pt->newton, (double)pt->ds, pt->unstable, (double)lead,
                          (double)pt->turn, pt->type == CONT_POINT_REGULAR ? "" : "  ",
                          pt->type == CONT_POINT_REGULAR ? "" : ContinuationPointTypes[pt->type]));
  }
  if (c->out[0]) { /* a failed write goes to a fallback file, and so do the later points */
    char      written[sizeof(c->out)];
    PetscBool fell;
    PetscCall(IOWriteFile("-o", c->out, WriteBranch, c, written, sizeof(written), &fell));
    if (fell) {
      PetscCall(PetscStrncpy(c->out, written, sizeof(c->out)));
      c->out_fallback = PETSC_TRUE;
    }
  }
  /* SIGINT/SIGTERM: the file has every point so far; stop here (a point is the step between two safe files) */
  PetscCheck(!IOInterrupted(), PETSC_COMM_SELF, PETSC_ERR_SIG,
             "interrupted by %s: %s holds the branch's %" PetscInt_FMT
             " points so far (go on with -cont_restart %s:%" PetscInt_FMT ")",
             IOSignalName(IOInterrupted()), c->out[0] ? c->out : "(no file)", c->npts, c->out, c->npts - 1);
  PetscFunctionReturn(0);
}

/* Schema (docs/output.md): /branch/points (one row per point: branch, period, type, mu, kappa_rms, kappa_max,
   residual, unstable, stable, newton, ds, test, nmult, legs, turn), /branch/multipliers (2 * CONT_MAX_MULT per row,
   zero padded beyond nmult), /branch/x (orbit unknowns), /branch/tangents (m + 1), /branch/vectors (critical
   vectors), /branch/positions and /branch/curvature (first stroboscopic state of each orbit). */
PetscErrorCode ContinuationWrite(Continuation c, IOFile f)
{
  const PetscInt np = c->npts, m = c->m, nc = 15;
  PetscInt       N, dim;
  PetscReal     *tab, *mult, *pos, *kap;
  StrobeSpace    space;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetBeads(c->fil, &N, &dim));
  if (!np) PetscFunctionReturn(0);
  PetscCall(PetscCalloc4(np * nc, &tab, np * 2 * CONT_MAX_MULT, &mult, np * N * dim, &pos, np * (N - 2), &kap));
  for (PetscInt i = 0; i < np; i++) {
    const ContinuationPoint *p   = &c->pts[i];
    PetscReal               *row = &tab[i * nc];
    Strobe                   s   = c->br[0].strobe; /* x -> positions depends on the space only, not the period */
    row[0] = p->branch, row[1] = p->period, row[2] = p->type, row[3] = p->mu, row[4] = p->kappa_rms,
    row[5] = p->kappa_max, row[6] = p->residual;
    row[7] = p->unstable, row[8] = p->unstable == 0, row[9] = p->newton, row[10] = p->ds, row[11] = p->test,
    row[12] = p->nmult, row[13] = p->legs, row[14] = p->turn;
    for (PetscInt k = 0; k < 2 * p->nmult; k++) mult[i * 2 * CONT_MAX_MULT + k] = p->mult[k];
    PetscCall(StrobeToPositions(s, &c->pts_x[i * m], &pos[i * N * dim]));
    PetscCall(FilamentCurvature(c->fil, &pos[i * N * dim], &kap[i * (N - 2)]));
  }
  PetscCall(StrobeGetSpace(c->br[0].strobe, &space));
  PetscCall(IOWriteTable(f, "/branch", "points", np, nc, 1, tab));
  PetscCall(IOWriteTable(f, "/branch", "multipliers", np, 2 * CONT_MAX_MULT, 1, mult));
  PetscCall(IOWriteTable(f, "/branch", "x", np, m, 1, c->pts_x));
  PetscCall(IOWriteTable(f, "/branch", "tangents", np, m + 1, 1, c->pts_tangent));
  PetscCall(IOWriteTable(f, "/branch", "vectors", np, m, 1, c->pts_vector));
  PetscCall(IOWriteTable(f, "/branch", "positions", np, N, dim, pos));
  PetscCall(IOWriteTable(f, "/branch", "curvature", np, N - 2, 1, kap));
  PetscCall(IOWriteFilament(f, "/branch", c->fil));
  PetscCall(IOWriteAttributeString(f, "/branch", "columns",
                                   "branch,period,type,mu,kappa_rms,kappa_max,residual,unstable,stable,newton,ds,test,"
                                   "nmult,legs,turn"));
  PetscCall(IOWriteAttributeString(f, "/branch", "types",
                                   "0 regular, 1 start, 2 end, 3 fold, 4 branch point, 5 period doubling, 6 "
                                   "Neimark-Sacker"));
  PetscCall(IOWriteAttributeString(f, "/branch", "space", StrobeSpaces[space]));
  PetscCall(IOWriteAttributeString(f, "/branch", "method", ContinuationTypes[c->type]));
  PetscCall(PetscFree4(tab, mult, pos, kap));
  PetscFunctionReturn(0);
}

/* The tables of a branch file that a restart reads, and a copy of its point: the caller frees them, also after an
   error (a point out of range, another N, a located point: user errors that end the program, which -malloc_dump
   then finds with nothing left) */
typedef struct {
  PetscReal *tab, *x, *t, *mult, *v, *y;
} RestartTables;

static PetscErrorCode StartFromFile(Continuation c, const char *spec, RestartTables *b)
{
  char       path[PETSC_MAX_PATH_LEN], *colon;
  PetscInt   k, rows, cols, r2, c2, nc;
  long long  kin = -1; /* the point as given, parsed in 64 bits: one past the PetscInt range is refused, not wrapped */
  PetscReal *tab, *x, *t, *mult;
  Start     *st;

  PetscFunctionBeginUser;
  PetscCheck(c->Y, PETSC_COMM_SELF, PETSC_ERR_ORDER, "call ContinuationSetUp() first");
  PetscCall(PetscStrncpy(path, spec, sizeof(path)));
  colon = strrchr(path, ':');
  if (colon) {
    char *end;
    errno = 0;
    kin   = strtoll(colon + 1, &end, 10);
    PetscCheck(*end == '\0' && end != colon + 1, PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
               "-cont_restart %s: must be <branch.h5>[:point], the point an integer", spec);
    PetscCheck(errno != ERANGE, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
               "-cont_restart %s: the point is out of range", spec);
    *colon = '\0';
  }
  PetscCall(IOReadTable(path, "/branch", "points", &rows, &cols, &b->tab));
  tab = b->tab;
  PetscCheck(cols >= 13 && cols <= 15, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "-cont_restart %s: /branch/points has %" PetscInt_FMT
             " columns, expected 15 (or 13, 14: older files without legs or turn)",
             spec, cols);
  nc = cols;
  PetscCheck(kin >= -rows && kin < rows, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-cont_restart %s: point %lld out of range [-%" PetscInt_FMT ", %" PetscInt_FMT ")", spec, kin, rows,
             rows);
  k = (PetscInt)(kin < 0 ? kin + rows : kin);
  PetscCall(IOReadTable(path, "/branch", "x", &r2, &c2, &b->x));
  x = b->x;
  PetscCheck(c2 == c->m, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "-cont_restart %s: the file's orbits have %" PetscInt_FMT " unknowns, this run %" PetscInt_FMT
             ": pass the file's -N/-orbit_space",
             spec, c2, c->m);
  PetscCall(IOReadTable(path, "/branch", "tangents", &r2, &c2, &b->t));
  PetscCall(IOReadTable(path, "/branch", "multipliers", &r2, &c2, &b->mult));
  t    = b->t;
  mult = b->mult;
  {
    const PetscReal *row = &tab[k * nc];
    PetscCheck((PetscInt)row[1] == c->br[0].p, PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
               "-cont_restart %s: point %" PetscInt_FMT " is on a period-%d branch; pass -p %d", spec, k, (int)row[1],
               (int)row[1]);
    const ContinuationPointType type    = (ContinuationPointType)(int)row[2];
    const PetscBool             located = (PetscBool)(row[10] <= 0);
    const PetscBool             sw      = (PetscBool)(located && (type == CONT_POINT_BP || type == CONT_POINT_PD));
    PetscCheck(!located || (sw && c->do_switch), PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
               "-cont_restart %s: point %" PetscInt_FMT
               " is a located %s, not a continuation step: restart from a regular point%s",
               spec, k, ContinuationPointTypes[type],
               sw ? ", or pass -cont_switch to follow the branch that leaves it" : "");
    ContinuationPoint pt = {0};
    pt.period = (PetscInt)row[1], pt.mu = row[3], pt.kappa_rms = row[4], pt.kappa_max = row[5], pt.residual = row[6];
    pt.unstable = (PetscInt)row[7], pt.newton = (PetscInt)row[9], pt.ds = row[10], pt.test = row[11];
    pt.nmult = (PetscInt)row[12];
    for (PetscInt i = 0; i < 2 * pt.nmult; i++) pt.mult[i] = mult[k * c2 + i];
    pt.legs = nc > 13 ? (PetscInt)row[13] : 1;
    pt.turn = nc > 14 ? row[14] : (PetscReal)NAN;
    PetscCheck(pt.legs >= 1 && pt.period % pt.legs == 0, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
               "-cont_restart %s: point %" PetscInt_FMT " has legs %" PetscInt_FMT
               ", which does not divide its period %" PetscInt_FMT,
               spec, k, pt.legs, pt.period);
    /* the same map as the branch's own (a period-2p branch from a doubling: the period-p map twice) */
    PetscCall(StrobeSetLegs(c->br[0].strobe, pt.legs));
    PetscCall(PetscArraycpy(c->tmp, &x[k * c->m], c->m));
    c->tmp[c->m] = PetscLogReal(row[3]);
    if (!sw) {
      PetscCall(ContPushStart(c, 0, -1, c->tmp, &t[k * (c->m + 1)], c->ds_set ? c->ds0 : row[10], c->reverse ? -1 : 1,
                              CONT_POINT_START, &st));
      st->pt = pt;
    } else { /* the located point is this run's point 0, and the branch that leaves it the run's start */
      PetscReal *v, *y;
      PetscCall(IOReadTable(path, "/branch", "vectors", &r2, &c2, &b->v));
      v = b->v;
      PetscCheck(c2 == c->m, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
                 "-cont_restart %s: /branch/vectors has %" PetscInt_FMT " columns, expected %" PetscInt_FMT, spec, c2,
                 c->m);
      PetscCall(PetscMalloc1(c->m + 1, &b->y)); /* not c->tmp: the solves in ContQueueSwitch() use it */
      y = b->y;
      PetscCall(PetscArraycpy(y, c->tmp, c->m + 1));
      const PetscInt n0 = c->nstarts;
      pt.type   = type;
      pt.branch = c->label = c->nlabels++;
      c->cur    = 0;
      PetscCall(ContAppendPoint(c, &pt, y, &t[k * (c->m + 1)], &v[k * c->m]));
      PetscCall(ContQueueSwitch(c, type, y, &t[k * (c->m + 1)], &v[k * c->m]));
      PetscCheck(c->nstarts == n0 + 1, PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
                 "-cont_restart %s: no direction off the %s of point %" PetscInt_FMT, spec,
                 ContinuationPointTypes[type], k);
    }
  }
  PetscFunctionReturn(0);
}

/* Restart from row k of a branch file: the point, its tangent, next step and multipliers, so that the run goes
   on exactly as the one that wrote the file. */
PetscErrorCode ContinuationSetStartFromFile(Continuation c, const char *spec)
{
  RestartTables  b = {NULL, NULL, NULL, NULL, NULL, NULL};
  PetscErrorCode ierr;

  PetscFunctionBeginUser;
  ierr = StartFromFile(c, spec, &b);
  PetscCall(PetscFree(b.tab));
  PetscCall(PetscFree(b.x));
  PetscCall(PetscFree(b.t));
  PetscCall(PetscFree(b.mult));
  PetscCall(PetscFree(b.v));
  PetscCall(PetscFree(b.y));
  PetscCall(ierr); /* reported already */
  PetscFunctionReturn(0);
}

/* -cont_known: the points of the earlier branch files named by the option, for JoinsBranch (same unknowns as this
   run). */
static PetscErrorCode ReadKnownFile(Continuation c, PetscInt f, PetscReal **ptab, PetscReal **px)
{
  const char *file = c->known_files[f];
  PetscInt    rows, cols, r2, c2;
  PetscReal  *tab, *x;

  PetscFunctionBeginUser;
  IOCallOption("-cont_known", IOReadTable(file, "/branch", "points", &rows, &cols, ptab));
  tab = *ptab;
  PetscCheck(cols >= 13 && cols <= 15, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "-cont_known %s: /branch/points has %" PetscInt_FMT " columns, expected 15 (or 13, 14: older files)",
             file, cols);
  IOCallOption("-cont_known", IOReadTable(file, "/branch", "x", &r2, &c2, px));
  x = *px;
  PetscCheck(c2 == c->m && r2 == rows, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED,
             "-cont_known %s: the file's orbits have %" PetscInt_FMT " unknowns, this run %" PetscInt_FMT
             ": pass the file's -N/-orbit_space",
             file, c2, c->m);
  PetscCall(PetscRealloc(sizeof(PetscReal) * 5 * (c->nknown + rows), &c->known_pts));
  PetscCall(PetscRealloc(sizeof(PetscReal) * c->m * (c->nknown + rows), &c->known_x));
  for (PetscInt i = 0; i < rows; i++) {
    PetscReal *k = &c->known_pts[5 * (c->nknown + i)];
    k[0] = f, k[1] = tab[i * cols], k[2] = tab[i * cols + 1], k[3] = cols > 13 ? tab[i * cols + 13] : 1,
    k[4] = PetscLogReal(tab[i * cols + 3]);
  }
  PetscCall(PetscArraycpy(&c->known_x[c->nknown * c->m], x, rows * c->m));
  c->nknown += rows;
  PetscFunctionReturn(0);
}

/* the tables of each file are freed here, also after an error (another N: a user error that ends the program) */
PetscErrorCode ContReadKnown(Continuation c)
{
  PetscFunctionBeginUser;
  for (PetscInt f = 0; f < c->nknown_files; f++) {
    PetscReal     *tab = NULL, *x = NULL;
    PetscErrorCode ierr = ReadKnownFile(c, f, &tab, &x);
    PetscCall(PetscFree(tab));
    PetscCall(PetscFree(x));
    PetscCall(ierr); /* reported already */
  }
  PetscFunctionReturn(0);
}

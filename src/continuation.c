/* Continuation of periodic orbits in lambda = log(mu). Unknowns y = (x, lambda); the corrector is a PETSc SNES
   (prefix -cont_, matrix-free Jacobian, GMRES) on G(y) = (F^p(x; e^lambda) - x, b.W (y - y_pred)) with the border b
   the last tangent (pseudo-arclength) or e_lambda (natural parameter), W = diag(1/m, ..., 1/m, 1) so that curvature
   (RMS) and lambda weigh alike. dF/dlambda is a central difference in lambda with the step sequence frozen, the same
   smooth-map device as D F^p v (strobe.c). Test functions on the multipliers and on the tangent locate special points
   by regula falsi along the arclength, with the orbit and its multipliers recomputed at every locator step. */
#include <continuation.h>
#include <private/filamentimpl.h>
#include <private/options.h>

const char *const ContinuationTypes[]      = {"arclength", "natural", "ContinuationType", "CONT_", NULL};
const char *const ContinuationPointTypes[] = {"regular", "start", "end", "fold", "branch point", "period doubling", "Neimark-Sacker", "ContinuationPointType", "CONT_POINT_", NULL};

#define CONT_MAX_BRANCH 8

typedef struct {
  Strobe    strobe;
  Stability stab;
  PetscInt  p;
  PetscInt  half;  /* a period-2p branch (its strobe created here): the slot of the period-p branch it doubles; -1: none */
} Branch;

typedef struct { /* where a branch starts: a point, its tangent (or none: computed with border e_lambda) */
  PetscInt   branch, parent, slot_parent; /* strobe slot, output point and (switches) the slot of the branch left */
  PetscReal *y, *t; /* m + 1 each; t may be NULL */
  PetscReal *pred;  /* a switch's predictor direction (t is its border); NULL for other starts */
  PetscReal  ds;
  PetscInt   dir;
  ContinuationPointType from;
  ContinuationPoint     pt; /* with the multipliers when restarting from a file (nmult > 0) */
} Start;

struct _p_Continuation {
  Integrator       integ;
  Filament         fil;
  Branch           br[CONT_MAX_BRANCH];
  PetscInt         nbr, cur, m, nlost, label, nlabels; /* cur: the strobe/stability slot; label: the output branch id */
  ContinuationType type;
  PetscReal        ds0, ds_min, ds_max, mu_min, mu_max, rtol, atol, fd_h, loc_tol, switch_ds, min_cos, max_corr;
  PetscInt         max_steps, dir, max_branches, max_newton;
  PetscBool        stab_on, do_switch, monitor, ds_set, reverse;
  /* the corrector */
  SNES       snes;
  KSP        ksp;
  Mat        J;
  Vec        Y, G, Z, E, Xm;
  PetscReal *ypred, *border, *flam, *ylin, *tmp, *tmp2;
  PetscBool  lin_valid;
  PetscReal  gx, xn, glam; /* |F - x|, |x| and the border residual at the last evaluated point */
  PetscInt   trial_failures; /* maps that failed at the corrector's trial points (since the last Correct()) */
  char       trial_failure[1024], refusal[1200]; /* the last failure's message; why Correct() refused its point */
  /* branch starts still to be run */
  Start    starts[CONT_MAX_BRANCH];
  PetscInt nstarts, nrun;
  /* results */
  ContinuationPoint *pts;
  PetscReal         *px, *pt, *pv; /* per point: x (m), tangent (m + 1), critical vector (m) */
  PetscInt           npts, cap;
  char               out[PETSC_MAX_PATH_LEN + 64];
  PetscBool          out_fallback; /* a write of out failed: out is now the fallback file that took the branch */
  /* branches known from earlier runs (-cont_known): per point file, branch, period, legs, lambda, and x (m) */
  PetscInt   nknown;
  PetscReal *ktab, *kx;
  char       knames[CONT_MAX_BRANCH][PETSC_MAX_PATH_LEN];
};

static PetscErrorCode ReadKnown(Continuation, PetscInt, char *[]);

static PetscReal WDot(Continuation c, const PetscReal a[], const PetscReal b[])
{
  PetscReal s = 0;
  for (PetscInt k = 0; k < c->m; k++) s += a[k] * b[k];
  return s / c->m + a[c->m] * b[c->m];
}

static PetscErrorCode SetLambda(Continuation c, PetscReal lam)
{
  PetscFunctionBeginUser;
  PetscCall(FilamentSetMu(c->fil, PetscExpReal(lam)));
  PetscFunctionReturn(0);
}

static Strobe CurStrobe(Continuation c)
{
  return c->br[c->cur].strobe;
}

static PetscErrorCode FormFunction(SNES snes, Vec Yv, Vec Gv, void *ctx)
{
  Continuation       c = (Continuation)ctx;
  const PetscScalar *y;
  PetscScalar       *g;
  PetscReal          gx = 0, xn = 0;

  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(Yv, &y));
  if (y[c->m] < PetscLogReal(c->mu_min) - 1 || y[c->m] > PetscLogReal(c->mu_max) + 1 || PetscIsInfOrNanReal(y[c->m])) {
    /* far outside the requested range (a wild Newton step): never integrate there, the line search backs off */
    PetscCall(VecRestoreArrayRead(Yv, &y));
    PetscCall(SNESSetFunctionDomainError(snes));
    PetscFunctionReturn(0);
  }
  PetscCall(VecGetArrayWrite(Gv, &g));
  PetscCall(SetLambda(c, y[c->m]));
  { /* a map that fails at a trial point (a wild Newton step: the N = 256 switch at 5.507e5 tried a shape with a
       bond strain of 10) is a domain error: the line search backs off or the step is refused, not an abort */
    PetscBool ok;
    PetscCall(StrobeTryApply(CurStrobe(c), y, g, &ok, c->trial_failure, sizeof(c->trial_failure)));
    if (!ok) {
      c->trial_failures++;
      c->lin_valid = PETSC_FALSE;
      PetscCall(VecRestoreArrayWrite(Gv, &g));
      PetscCall(VecRestoreArrayRead(Yv, &y));
      PetscCall(SNESSetFunctionDomainError(snes));
      PetscFunctionReturn(0);
    }
  }
  for (PetscInt k = 0; k < c->m; k++) {
    g[k] -= y[k];
    gx += g[k] * g[k];
    xn += y[k] * y[k];
    c->tmp[k] = y[k] - c->ypred[k];
  }
  c->tmp[c->m] = y[c->m] - c->ypred[c->m];
  g[c->m]      = WDot(c, c->border, c->tmp);
  c->gx        = PetscSqrtReal(gx);
  c->xn        = PetscSqrtReal(xn);
  c->glam      = g[c->m];
  c->lin_valid = PETSC_FALSE;
  PetscCall(VecRestoreArrayWrite(Gv, &g));
  PetscCall(VecRestoreArrayRead(Yv, &y));
  PetscFunctionReturn(0);
}

/* The linearisation at y: steps recorded at (x, mu) and dF/dlambda there (frozen steps, central difference). */
static PetscErrorCode Linearize(Continuation c, const PetscReal y[])
{
  const PetscInt m = c->m;
  Strobe         s = CurStrobe(c);
  PetscBool      same = c->lin_valid;

  PetscFunctionBeginUser;
  for (PetscInt k = 0; same && k <= m; k++) same = (PetscBool)(c->ylin[k] == y[k]);
  if (same) PetscFunctionReturn(0);
  PetscCall(SetLambda(c, y[m]));
  PetscCall(StrobeRecordAt(s, y));
  PetscCall(SetLambda(c, y[m] + c->fd_h));
  PetscCall(StrobeApplyFrozen(s, y, c->tmp));
  PetscCall(SetLambda(c, y[m] - c->fd_h));
  PetscCall(StrobeApplyFrozen(s, y, c->tmp2));
  PetscCall(SetLambda(c, y[m]));
  for (PetscInt k = 0; k < m; k++) c->flam[k] = (c->tmp[k] - c->tmp2[k]) / (2 * c->fd_h);
  PetscCall(PetscArraycpy(c->ylin, y, m + 1));
  c->lin_valid = PETSC_TRUE;
  PetscFunctionReturn(0);
}

static PetscErrorCode FormJacobian(SNES snes, Vec Yv, Mat A, Mat P, void *ctx)
{
  Continuation       c = (Continuation)ctx;
  const PetscScalar *y;

  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(Yv, &y));
  PetscCall(Linearize(c, y));
  PetscCall(VecRestoreArrayRead(Yv, &y));
  PetscFunctionReturn(0);
}

/* [v; nu] -> [D F^p v - v + dF/dlambda nu; b.W (v, nu)] */
static PetscErrorCode JacobianMult(Mat A, Vec V, Vec Yv)
{
  Continuation       c;
  const PetscScalar *v;
  PetscScalar       *y;

  PetscFunctionBeginUser;
  PetscCall(MatShellGetContext(A, &c));
  PetscCall(VecGetArrayRead(V, &v));
  PetscCall(VecGetArrayWrite(Yv, &y));
  PetscCall(StrobeDerivative(CurStrobe(c), v, y));
  for (PetscInt k = 0; k < c->m; k++) y[k] += c->flam[k] * v[c->m] - v[k];
  y[c->m] = WDot(c, c->border, v);
  PetscCall(VecRestoreArrayWrite(Yv, &y));
  PetscCall(VecRestoreArrayRead(V, &v));
  PetscFunctionReturn(0);
}

static PetscErrorCode Converged(SNES snes, PetscInt it, PetscReal xnorm, PetscReal snorm, PetscReal fnorm, SNESConvergedReason *reason, void *ctx)
{
  Continuation c = (Continuation)ctx;

  PetscFunctionBeginUser;
  PetscCall(SNESConvergedDefault(snes, it, xnorm, snorm, fnorm, reason, NULL));
  if (*reason == SNES_CONVERGED_ITERATING && PetscAbsReal(c->glam) <= 1e-10) {
    if (c->gx <= c->rtol * c->xn) *reason = SNES_CONVERGED_FNORM_RELATIVE;
    else if (c->gx <= c->atol) *reason = SNES_CONVERGED_FNORM_ABS;
  }
  PetscFunctionReturn(0);
}

PetscErrorCode ContinuationCreate(Strobe strobe, Continuation *cont)
{
  Continuation c;

  PetscFunctionBeginUser;
  PetscCall(PetscCalloc1(1, &c));
  PetscCall(StrobeGetIntegrator(strobe, &c->integ));
  PetscCall(IntegratorGetFilament(c->integ, &c->fil));
  c->br[0].strobe = strobe;
  c->br[0].half   = -1;
  PetscCall(StrobeGetPeriods(strobe, &c->br[0].p));
  c->nbr          = 1;
  c->type         = CONT_ARCLENGTH;
  c->ds0          = 0.05;
  c->ds_min       = 1e-4;
  c->ds_max       = 0.5;
  c->mu_min       = 1e3;
  c->mu_max       = 1e9;
  c->rtol         = 1e-8;
  c->atol         = -1;
  c->fd_h         = 1e-5;
  c->loc_tol      = 1e-4;
  c->switch_ds    = -1; /* -cont_ds unless set */
  c->min_cos      = 0.9;
  c->max_corr     = 0.5;
  c->max_steps    = 20;
  c->max_newton   = 8;
  c->dir          = 1;
  c->max_branches = 3;
  c->stab_on      = PETSC_TRUE;
  *cont           = c;
  PetscFunctionReturn(0);
}

static PetscErrorCode BranchSetUp(Continuation c, Branch *b)
{
  PetscFunctionBeginUser;
  if (c->stab_on && !b->stab) {
    PetscCall(StabilityCreate(b->strobe, &b->stab));
    PetscCall(StabilitySetFromOptions(b->stab));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode ContinuationSetFromOptions(Continuation c)
{
  PetscFunctionBeginUser;
  PetscCall(StrobeGetSize(c->br[0].strobe, &c->m));
  if (c->atol < 0) c->atol = 1e-10 * c->m;
  PetscOptionsBegin(PETSC_COMM_SELF, "cont_", "Continuation of orbit branches in log(mu)", "Continuation");
  PetscCall(OFOptionsEnum("-type", "Continuation: pseudo-arclength in (curvature, log mu) or natural parameter (log mu)", "", ContinuationTypes, (PetscEnum)c->type, (PetscEnum *)&c->type, NULL));
  PetscCall(OFOptionsReal("-ds", "First step (weighted arclength; in log mu for -cont_type natural); with -cont_restart it replaces the file's next step", "", c->ds0, &c->ds0, &c->ds_set));
  PetscCall(OFOptionsReal("-ds_min", "Smallest step before the branch is given up (> 0)", "", c->ds_min, &c->ds_min, NULL));
  PetscCall(OFOptionsReal("-ds_max", "Largest step (>= -cont_ds_min)", "", c->ds_max, &c->ds_max, NULL));
  PetscCall(OFOptionsReal("-mu_min", "Stop below this mu (> 0)", "", c->mu_min, &c->mu_min, NULL));
  PetscCall(OFOptionsReal("-mu_max", "Stop above this mu (> -cont_mu_min)", "", c->mu_max, &c->mu_max, NULL));
  PetscCall(OFOptionsInt("-max_steps", "Steps per branch (>= 1)", "", c->max_steps, &c->max_steps, NULL));
  PetscCall(OFOptionsInt("-direction", "Initial direction in mu: 1 (increasing) or -1; a restart goes on along the file's tangent (see -cont_reverse)", "", c->dir, &c->dir, NULL));
  PetscCall(OFOptionsReal("-rtol", "Corrector converged when |F^p(x) - x| <= rtol |x| (> 0)", "", c->rtol, &c->rtol, NULL));
  PetscCall(OFOptionsReal("-atol", "... or when |F^p(x) - x| <= atol (> 0; default 1e-10 times the number of unknowns)", "", c->atol, &c->atol, NULL));
  PetscCall(OFOptionsInt("-max_newton", "Corrector iterations before the step is halved (>= 1)", "", c->max_newton, &c->max_newton, NULL));
  PetscCall(OFOptionsReal("-fd_h", "Step in log mu of the central difference dF/dlog(mu) (in (0, 0.01])", "", c->fd_h, &c->fd_h, NULL));
  PetscCall(OFOptionsReal("-min_cos", "Reject a step whose tangent turns by more than acos(min_cos) (in (0, 1))", "", c->min_cos, &c->min_cos, NULL));
  PetscCall(OFOptionsReal("-max_correction", "Reject a step whose corrector moves the point farther from the prediction than this fraction of the step: it jumped to another branch (in (0, 1])", "", c->max_corr, &c->max_corr, NULL));
  PetscCall(PetscOptionsBool("-stab", "Floquet multipliers at every point (needed for bifurcations other than folds)", "", c->stab_on, &c->stab_on, NULL));
  PetscCall(OFOptionsReal("-locate_tol", "A special point is located when its test function is below this (> 0)", "", c->loc_tol, &c->loc_tol, NULL));
  PetscCall(PetscOptionsBool("-reverse", "With -cont_restart: go back along the file's tangent instead of on (the other side of a branch point, say)", "", c->reverse, &c->reverse, NULL));
  PetscCall(PetscOptionsBool("-switch", "Follow the branches that emanate at period doublings and branch points", "", c->do_switch, &c->do_switch, NULL));
  {
    char     *files[CONT_MAX_BRANCH];
    PetscInt  nf = CONT_MAX_BRANCH;
    PetscBool set;
    PetscCall(OFOptionsStringArray("-known", "Branch files of earlier runs (a.h5,b.h5,...): a branch that runs along one of theirs stops there", "", files, &nf, &set));
    if (set) {
      PetscCall(ReadKnown(c, nf, files));
      for (PetscInt f = 0; f < nf; f++) PetscCall(PetscFree(files[f]));
    }
  }
  PetscCall(OFOptionsInt("-max_branches", "Branches per run including the first (1..8)", "", c->max_branches, &c->max_branches, NULL));
  {
    PetscBool set;
    if (c->switch_ds < 0) c->switch_ds = c->ds0; /* the default, shown by -help */
    PetscCall(OFOptionsReal("-switch_ds", "First step off a branch point or period doubling along the new branch (weighted arclength, > 0; default -cont_ds), halved on failure", "", c->switch_ds, &c->switch_ds, &set));
    PetscCheck(!set || c->switch_ds > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-cont_switch_ds %g: must be > 0", (double)c->switch_ds);
  }
  PetscCall(PetscOptionsBool("-monitor", "One line per point", "", c->monitor, &c->monitor, NULL));
  PetscOptionsEnd();
  PetscCheck(c->ds0 > 0 && c->ds_min > 0 && c->ds_max >= c->ds_min, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-cont_ds %g -cont_ds_min %g -cont_ds_max %g: need 0 < ds_min <= ds_max and ds > 0", (double)c->ds0, (double)c->ds_min, (double)c->ds_max);
  PetscCheck(c->mu_min > 0 && c->mu_max > c->mu_min, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-cont_mu_min %g -cont_mu_max %g: need 0 < mu_min < mu_max", (double)c->mu_min, (double)c->mu_max);
  PetscCheck(c->max_steps >= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-cont_max_steps %" PetscInt_FMT ": must be >= 1", c->max_steps);
  PetscCheck(c->dir == 1 || c->dir == -1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-cont_direction %" PetscInt_FMT ": must be 1 or -1", c->dir);
  PetscCheck(c->rtol > 0 && c->atol > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-cont_rtol %g -cont_atol %g: must be > 0", (double)c->rtol, (double)c->atol);
  PetscCheck(c->max_newton >= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-cont_max_newton %" PetscInt_FMT ": must be >= 1", c->max_newton);
  PetscCheck(c->fd_h > 0 && c->fd_h <= 0.01, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-cont_fd_h %g: must be in (0, 0.01]", (double)c->fd_h);
  PetscCheck(c->min_cos > 0 && c->min_cos < 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-cont_min_cos %g: must be in (0, 1)", (double)c->min_cos);
  PetscCheck(c->max_corr > 0 && c->max_corr <= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-cont_max_correction %g: must be in (0, 1]", (double)c->max_corr);
  PetscCheck(c->loc_tol > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-cont_locate_tol %g: must be > 0", (double)c->loc_tol);
  PetscCheck(c->max_branches >= 1 && c->max_branches <= CONT_MAX_BRANCH, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-cont_max_branches %" PetscInt_FMT ": must be in [1, %d]", c->max_branches, CONT_MAX_BRANCH);
  PetscCheck(!c->do_switch || c->stab_on, PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP, "-cont_switch needs the multipliers: drop -cont_stab 0");

  PetscCall(PetscMalloc6(c->m + 1, &c->ypred, c->m + 1, &c->border, c->m, &c->flam, c->m + 1, &c->ylin, c->m + 1, &c->tmp, c->m + 1, &c->tmp2));
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, c->m + 1, &c->Y));
  PetscCall(VecDuplicate(c->Y, &c->G));
  PetscCall(VecDuplicate(c->Y, &c->Z));
  PetscCall(VecDuplicate(c->Y, &c->E));
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, c->m, &c->Xm));
  PetscCall(MatCreateShell(PETSC_COMM_SELF, c->m + 1, c->m + 1, c->m + 1, c->m + 1, c, &c->J));
  PetscCall(MatShellSetOperation(c->J, MATOP_MULT, (void (*)(void))JacobianMult));
  PetscCall(SNESCreate(PETSC_COMM_SELF, &c->snes));
  PetscCall(SNESSetOptionsPrefix(c->snes, "cont_"));
  PetscCall(SNESSetFunction(c->snes, c->G, FormFunction, c));
  PetscCall(SNESSetJacobian(c->snes, c->J, c->J, FormJacobian, c));
  PetscCall(SNESSetConvergenceTest(c->snes, Converged, c, NULL));
  PetscCall(SNESSetTolerances(c->snes, 0, 0, 1e-14, c->max_newton, 100000));
  PetscCall(SNESGetKSP(c->snes, &c->ksp));
  PetscCall(KSPSetType(c->ksp, KSPGMRES));
  PetscCall(KSPSetTolerances(c->ksp, 1e-10, 1e-50, PETSC_DEFAULT, 200));
  {
    PC pc;
    PetscCall(KSPGetPC(c->ksp, &pc));
    PetscCall(PCSetType(pc, PCNONE));
  }
  PetscCall(SNESSetFromOptions(c->snes));
  PetscCall(BranchSetUp(c, &c->br[0]));
  PetscFunctionReturn(0);
}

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

static PetscErrorCode PushStart(Continuation c, PetscInt branch, PetscInt parent, const PetscReal y[], const PetscReal t[], PetscReal ds, PetscInt dir, ContinuationPointType from, Start **st)
{
  Start *s;

  PetscFunctionBeginUser;
  PetscCheck(c->nstarts < CONT_MAX_BRANCH, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "more than %d branch starts", CONT_MAX_BRANCH);
  s = &c->starts[c->nstarts++];
  PetscCall(PetscMemzero(s, sizeof(*s)));
  s->branch = branch;
  s->parent = parent;
  s->ds     = ds;
  s->dir    = dir;
  s->from   = from;
  PetscCall(PetscMalloc1(c->m + 1, &s->y));
  PetscCall(PetscArraycpy(s->y, y, c->m + 1));
  if (t) {
    PetscCall(PetscMalloc1(c->m + 1, &s->t));
    PetscCall(PetscArraycpy(s->t, t, c->m + 1));
  }
  if (st) *st = s;
  PetscFunctionReturn(0);
}

PetscErrorCode ContinuationSetStart(Continuation c, const PetscReal x[], PetscReal mu)
{
  PetscFunctionBeginUser;
  PetscCheck(c->Y, PETSC_COMM_SELF, PETSC_ERR_ORDER, "call ContinuationSetFromOptions() first");
  PetscCheck(mu > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "start mu %g must be > 0", (double)mu);
  PetscCall(PetscArraycpy(c->tmp, x, c->m));
  c->tmp[c->m] = PetscLogReal(mu);
  PetscCall(PushStart(c, 0, -1, c->tmp, NULL, c->ds0, c->dir, CONT_POINT_START, NULL));
  PetscFunctionReturn(0);
}

/* GMRES failed in a corrector or tangent solve at log mu lam: the products' step is refined for the rest of the
   branch (StrobeRefineDerivativeStep, which says why; -orbit_fd_h_min) and the solve is repeated. *refined: false at
   the floor, and the failure stands. */
static PetscErrorCode RefineProducts(Continuation c, const char *what, PetscReal lam, PetscBool *refined)
{
  PetscReal h;

  PetscFunctionBeginUser;
  PetscCall(StrobeRefineDerivativeStep(CurStrobe(c), refined));
  if (!*refined) PetscFunctionReturn(0);
  PetscCall(StrobeGetDerivativeStep(CurStrobe(c), &h));
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: GMRES failed in the %s solve at mu = %.6e; the products D F^p v are now central differences at relative step %g on this branch (-orbit_fd_h_min), and the solve is repeated\n", what, (double)PetscExpReal(lam), (double)h));
  PetscFunctionReturn(0);
}

/* The corrector from the prediction y0 + s d with border b; on success y holds the point. A corrector that moved the
   point farther from the prediction than maxcorr times the step jumped to another branch and is refused: on a smooth
   branch that distance is O(s^2) (0.06-0.09 s on the N = 256 shape branch), while the jump from the buckled orbit at
   5.5e5 onto a straight rod that 0.5 catches was 0.73 s, and 1 (the old bound) let it through. */
static PetscErrorCode Correct(Continuation c, const PetscReal y0[], const PetscReal d[], PetscReal s, const PetscReal b[], PetscReal maxcorr, PetscReal y[], PetscInt *its, PetscBool *ok)
{
  SNESConvergedReason reason;
  PetscScalar        *a;

  PetscFunctionBeginUser;
  *its = 0;
  for (PetscInt k = 0; k <= c->m; k++) c->ypred[k] = y0[k] + s * d[k];
  PetscCall(PetscArraycpy(c->border, b, c->m + 1));
  PetscCall(VecGetArrayWrite(c->Y, &a));
  PetscCall(PetscArraycpy(a, c->ypred, c->m + 1));
  PetscCall(VecRestoreArrayWrite(c->Y, &a));
  *ok                = PETSC_FALSE;
  c->trial_failures = 0;
  c->refusal[0]     = 0;
  if (c->ypred[c->m] < PetscLogReal(c->mu_min) - 1 || c->ypred[c->m] > PetscLogReal(c->mu_max) + 1) { /* far outside: not worth a solve */
    PetscCall(PetscStrcpy(c->refusal, "the prediction is far outside -cont_mu_min/-cont_mu_max"));
    PetscFunctionReturn(0);
  }
  for (;;) {
    PetscBool refined = PETSC_FALSE;
    PetscCall(SNESSolve(c->snes, NULL, c->Y));
    PetscCall(SNESGetConvergedReason(c->snes, &reason));
    PetscCall(SNESGetIterationNumber(c->snes, its));
    if (reason == SNES_DIVERGED_LINEAR_SOLVE) PetscCall(RefineProducts(c, "corrector", c->ypred[c->m], &refined));
    if (!refined) break;
    PetscCall(VecGetArrayWrite(c->Y, &a)); /* the same step again from its prediction */
    PetscCall(PetscArraycpy(a, c->ypred, c->m + 1));
    PetscCall(VecRestoreArrayWrite(c->Y, &a));
    c->trial_failures = 0;
  }
  *ok = (PetscBool)(reason > 0);
  if (!*ok && c->trial_failures) PetscCall(PetscSNPrintf(c->refusal, sizeof(c->refusal), "the map failed at %" PetscInt_FMT " trial point(s), the last: %s", c->trial_failures, c->trial_failure));
  else if (!*ok) PetscCall(PetscSNPrintf(c->refusal, sizeof(c->refusal), "not converged: %s", SNESConvergedReasons[reason]));
  PetscCall(VecGetArrayRead(c->Y, (const PetscScalar **)&a));
  PetscCall(PetscArraycpy(y, a, c->m + 1));
  PetscCall(VecRestoreArrayRead(c->Y, (const PetscScalar **)&a));
  if (*ok) {
    PetscReal dist;
    for (PetscInt k = 0; k <= c->m; k++) c->tmp2[k] = y[k] - c->ypred[k];
    const PetscReal step = PetscAbsReal(s) * PetscSqrtReal(WDot(c, d, d));
    dist                 = PetscSqrtReal(WDot(c, c->tmp2, c->tmp2));
    if (dist > PetscMax(maxcorr * step, c->ds_min)) {
      *ok = PETSC_FALSE;
      PetscCall(PetscSNPrintf(c->refusal, sizeof(c->refusal), "jumped %.2f steps", (double)(dist / step)));
      if (c->monitor) PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: the corrector moved the point %.2f steps from the prediction at mu = %.6e (-cont_max_correction %g): a jump\n", (double)(dist / step), (double)PetscExpReal(y[c->m]), (double)maxcorr));
    }
  }
  PetscFunctionReturn(0);
}

/* The unit (W-norm) tangent at y: [D_x G; b^T W] t = e_{m+1}, so that b.W t > 0 keeps the orientation of b. */
static PetscErrorCode Tangent(Continuation c, const PetscReal y[], const PetscReal b[], PetscReal t[], PetscBool *ok)
{
  KSPConvergedReason reason;
  const PetscScalar *z;
  PetscReal          nrm;

  PetscFunctionBeginUser;
  PetscCall(Linearize(c, y));
  PetscCall(PetscArraycpy(c->border, b, c->m + 1));
  PetscCall(VecSet(c->E, 0));
  PetscCall(VecSetValue(c->E, c->m, 1, INSERT_VALUES));
  PetscCall(VecAssemblyBegin(c->E));
  PetscCall(VecAssemblyEnd(c->E));
  PetscCall(KSPSetOperators(c->ksp, c->J, c->J));
  for (;;) {
    PetscBool refined = PETSC_FALSE;
    PetscCall(KSPSolve(c->ksp, c->E, c->Z));
    PetscCall(KSPGetConvergedReason(c->ksp, &reason));
    if (reason < 0) PetscCall(RefineProducts(c, "tangent", y[c->m], &refined));
    if (!refined) break;
  }
  *ok = (PetscBool)(reason > 0);
  if (!*ok) {
    PetscCall(PetscInfo(c->snes, "tangent solve failed at mu = %g: %s\n", (double)PetscExpReal(y[c->m]), KSPConvergedReasons[reason]));
    PetscFunctionReturn(0);
  }
  PetscCall(VecGetArrayRead(c->Z, &z));
  PetscCall(PetscArraycpy(t, z, c->m + 1));
  PetscCall(VecRestoreArrayRead(c->Z, &z));
  nrm = PetscSqrtReal(WDot(c, t, t));
  for (PetscInt k = 0; k <= c->m; k++) t[k] /= nrm;
  PetscFunctionReturn(0);
}

/* The end-to-end turn over the map at y = (x, log mu) (one adaptive evaluation), for a restart point whose file
   has no turn column */
static PetscErrorCode MeasureTurn(Continuation c, const PetscReal y[], PetscReal *turn)
{
  PetscReal *fx;

  PetscFunctionBeginUser;
  PetscCall(PetscMalloc1(c->m, &fx));
  PetscCall(SetLambda(c, y[c->m]));
  PetscCall(StrobeApply(CurStrobe(c), y, fx));
  PetscCall(StrobeGetTurn(CurStrobe(c), turn));
  PetscCall(PetscFree(fx));
  c->lin_valid = PETSC_FALSE; /* the evaluation recorded steps of its own */
  PetscFunctionReturn(0);
}

/* Multipliers, curvature measures and the residual of the point y (the residual of the last corrector evaluation). */
static PetscErrorCode Evaluate(Continuation c, const PetscReal y[], ContinuationPoint *pt)
{
  const PetscInt N = c->fil->N;
  PetscReal     *R, *kap, s2 = 0;
  PetscInt       n;

  PetscFunctionBeginUser;
  pt->branch   = c->label;
  pt->period   = c->br[c->cur].p;
  pt->mu       = PetscExpReal(y[c->m]);
  pt->residual = c->gx; /* of the corrector's last evaluation, at y */
  PetscCall(StrobeGetTurn(CurStrobe(c), &pt->turn)); /* the same evaluation's */
  PetscCall(StrobeGetLegs(CurStrobe(c), &pt->legs));
  PetscCall(FilamentGetStateSize(c->fil, &n));
  PetscCall(PetscMalloc2(n, &R, N - 2, &kap));
  PetscCall(StrobeToPositions(CurStrobe(c), y, R));
  PetscCall(FilamentCurvature(c->fil, R, kap));
  pt->kappa_max = 0;
  for (PetscInt i = 0; i < N - 2; i++) {
    s2 += kap[i] * kap[i];
    pt->kappa_max = PetscMax(pt->kappa_max, PetscAbsReal(kap[i]));
  }
  pt->kappa_rms = PetscSqrtReal(s2 / (N - 2));
  PetscCall(PetscFree2(R, kap));
  pt->nmult    = 0;
  pt->unstable = -1;
  if (c->stab_on) {
    const PetscReal *re, *im;
    PetscInt         k;
    PetscScalar     *a;
    Stability        st = c->br[c->cur].stab;
    PetscCall(SetLambda(c, y[c->m]));
    PetscCall(VecGetArrayWrite(c->Xm, &a));
    PetscCall(PetscArraycpy(a, y, c->m));
    PetscCall(VecRestoreArrayWrite(c->Xm, &a));
    PetscCall(StabilitySolve(st, c->Xm));
    PetscCall(StabilityGetMultipliers(st, &k, &re, &im, NULL));
    PetscCall(StabilityGetUnstableCount(st, &pt->unstable));
    pt->nmult = PetscMin(k, CONT_MAX_MULT);
    for (PetscInt i = 0; i < pt->nmult; i++) {
      pt->mult[2 * i]     = re[i];
      pt->mult[2 * i + 1] = im[i];
    }
    c->lin_valid = PETSC_FALSE; /* the stability solve recorded steps of its own */
  }
  PetscFunctionReturn(0);
}

/* The ranking key of multiplier i for a test of this type (larger first): the value (BP), minus the value (PD), the
   modulus of a pair, taken once by its member with im > 0 (NS); false where the multiplier is not of that kind */
static PetscBool RankKey(const ContinuationPoint *pt, ContinuationPointType type, PetscInt i, PetscReal *key)
{
  const PetscReal re = pt->mult[2 * i], im = pt->mult[2 * i + 1];

  if (type == CONT_POINT_NS) *key = PetscHypotReal(re, im);
  else *key = type == CONT_POINT_BP ? re : -re;
  return (PetscBool)(type == CONT_POINT_NS ? im > 0 : im == 0);
}

/* The critical multiplier of a test, the one that crosses between the bracket's ends: for BP the real multiplier of
   rank `rank` by decreasing value, for PD by increasing value, for NS the complex pair of that rank by decreasing
   modulus (0: the largest), where rank is the number beyond +1 (BP), beyond -1 (PD) or of pairs outside the circle
   (NS) at the end with fewer of them. ("The multiplier nearest the crossing" can be a different one at each end when
   another stays just beyond it: on the N = 32 diagram's straight branch it gave an NS test function of the same sign
   at both ends, and a locator that ran to a point 0.27 off the circle; on its buckled branch a BP bracket with 1.047
   and 1.042 at the ends.) g is the signed test function, idx the multiplier (-1: none of that kind). */
static void TestFunction(const ContinuationPoint *pt, ContinuationPointType type, PetscInt rank, PetscReal *g, PetscInt *idx)
{
  *idx = -1;
  *g   = 0;
  for (PetscInt i = 0; i < pt->nmult; i++) {
    PetscReal ki, kj;
    PetscInt  before = 0; /* multipliers of the same kind ranked before this one (ties by index) */
    if (!RankKey(pt, type, i, &ki)) continue;
    for (PetscInt j = 0; j < pt->nmult; j++)
      if (j != i && RankKey(pt, type, j, &kj)) before += (kj > ki || (kj == ki && j < i));
    if (before != rank) continue;
    *g   = type == CONT_POINT_PD ? 1 - ki : ki - 1; /* |m| - 1 (NS), m - 1 (BP), m + 1 (PD) */
    *idx = i;
    return;
  }
}

static void Counts(const ContinuationPoint *pt, PetscInt *np, PetscInt *nm, PetscInt *nc)
{
  *np = *nm = *nc = 0;
  for (PetscInt i = 0; i < pt->nmult; i++) {
    const PetscReal re = pt->mult[2 * i], im = pt->mult[2 * i + 1];
    if (im == 0 && re > 1) (*np)++;
    else if (im == 0 && re < -1) (*nm)++;
    else if (im != 0 && PetscHypotReal(re, im) > 1) (*nc)++;
  }
}

/* Which special points lie between two neighbouring points of a branch, from the tangent's turn (fold) and the
   multipliers (p0, p1 NULL or without multipliers: folds only). A real multiplier crossing +1 (BP) or -1 (PD) changes
   the parity of the count of real multipliers beyond it; a complex pair crossing the circle (NS) changes the count of
   complex multipliers outside by 2 and the total outside by 2. A pair that meets the real axis outside the circle and
   splits into two reals (or the reverse) moves 2 between the counts with the total and both parities kept: no
   bifurcation. Anything else that changes the complex count is reported as NS, also in one step with a BP or PD
   (on the straight branch at N = 32 a real multiplier came back in through +1 and a pair went out within one step);
   the locator then finds out from its test function (no sign change: not located). At a fold the +1 crossing is the
   fold's own, not a branch point. */
PetscErrorCode ContinuationCrossings(const ContinuationPoint *p0, const ContinuationPoint *p1, PetscBool fold, PetscBool has[])
{
  PetscFunctionBeginUser;
  for (PetscInt k = 0; k <= CONT_POINT_NS; k++) has[k] = PETSC_FALSE;
  has[CONT_POINT_FOLD] = fold;
  if (p0 && p1 && p0->nmult && p1->nmult) {
    PetscInt  np0, nm0, nc0, np1, nm1, nc1;
    PetscBool collision;
    Counts(p0, &np0, &nm0, &nc0);
    Counts(p1, &np1, &nm1, &nc1);
    collision          = (PetscBool)((np0 - np1) % 2 == 0 && (nm0 - nm1) % 2 == 0 && np0 + nm0 + nc0 == np1 + nm1 + nc1);
    has[CONT_POINT_BP] = (PetscBool)(!fold && (np0 - np1) % 2);
    has[CONT_POINT_PD] = (PetscBool)((nm0 - nm1) % 2 != 0);
    has[CONT_POINT_NS] = (PetscBool)(nc0 != nc1 && !collision);
  }
  PetscFunctionReturn(0);
}

/* Whether the change of the multipliers between two neighbouring points is at most one event: nothing, a real through
   +1 (BP or fold) or -1 (PD), a complex pair through the circle (NS), or a pair meeting the real axis outside it
   (collision: 2 moved between the complex and a real count, none across the circle). Anything else needs a shorter
   step to be resolved. */
PetscErrorCode ContinuationStepResolved(const ContinuationPoint *p0, const ContinuationPoint *p1, PetscBool *one)
{
  PetscInt np0, nm0, nc0, np1, nm1, nc1, dp, dm, dc;

  PetscFunctionBeginUser;
  *one = PETSC_TRUE;
  if (!p0 || !p1 || !p0->nmult || !p1->nmult) PetscFunctionReturn(0);
  Counts(p0, &np0, &nm0, &nc0);
  Counts(p1, &np1, &nm1, &nc1);
  dp = np1 - np0, dm = nm1 - nm0, dc = nc1 - nc0;
  if (dc == 0 && PetscAbsInt(dp) + PetscAbsInt(dm) <= 1) PetscFunctionReturn(0);              /* nothing, BP/fold, PD */
  if (dp == 0 && dm == 0 && PetscAbsInt(dc) == 2) PetscFunctionReturn(0);                     /* NS */
  if (PetscAbsInt(dc) == 2 && dp + dm + dc == 0 && (dp == 0 || dm == 0)) PetscFunctionReturn(0); /* collision */
  *one = PETSC_FALSE;
  PetscFunctionReturn(0);
}

/* The test function of a crossing of the given type (BP, PD, NS) between p0 and p1, evaluated at pt (p0, p1 or a
   point between): what the locator drives to 0. idx: the critical multiplier of pt (-1: none). */
PetscErrorCode ContinuationTestFunction(const ContinuationPoint *p0, const ContinuationPoint *p1, const ContinuationPoint *pt, ContinuationPointType type, PetscReal *g, PetscInt *idx)
{
  PetscInt np0, nm0, nc0, np1, nm1, nc1, rank;

  PetscFunctionBeginUser;
  Counts(p0, &np0, &nm0, &nc0);
  Counts(p1, &np1, &nm1, &nc1);
  rank = type == CONT_POINT_NS ? PetscMin(nc0, nc1) / 2 : (type == CONT_POINT_BP ? PetscMin(np0, np1) : PetscMin(nm0, nm1));
  TestFunction(pt, type, rank, g, idx);
  PetscFunctionReturn(0);
}

static PetscErrorCode AppendPoint(Continuation c, const ContinuationPoint *pt, const PetscReal y[], const PetscReal t[], const PetscReal v[])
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
      PetscCall(PetscArraycpy(x2, c->px, c->npts * m));
      PetscCall(PetscArraycpy(t2, c->pt, c->npts * (m + 1)));
      PetscCall(PetscArraycpy(v2, c->pv, c->npts * m));
    }
    PetscCall(PetscFree4(c->pts, c->px, c->pt, c->pv));
    c->pts = p2, c->px = x2, c->pt = t2, c->pv = v2, c->cap = cap;
  }
  c->pts[c->npts] = *pt;
  PetscCall(PetscArraycpy(&c->px[c->npts * m], y, m));
  PetscCall(PetscArraycpy(&c->pt[c->npts * (m + 1)], t, m + 1));
  if (v) PetscCall(PetscArraycpy(&c->pv[c->npts * m], v, m));
  else PetscCall(PetscArrayzero(&c->pv[c->npts * m], m));
  c->npts++;
  if (c->monitor || pt->type != CONT_POINT_REGULAR) {
    PetscReal lead = pt->nmult ? PetscHypotReal(pt->mult[0], pt->mult[1]) : -1;
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont %3" PetscInt_FMT "  branch %" PetscInt_FMT " (p %" PetscInt_FMT ")  mu %.6e  kappa rms %.4e max %.4e  Newton %" PetscInt_FMT "  ds %.3e  unstable %" PetscInt_FMT "  |m|max %.6f  turn %+.1e%s%s\n", c->npts - 1, pt->branch, pt->period, (double)pt->mu,
                          (double)pt->kappa_rms, (double)pt->kappa_max, pt->newton, (double)pt->ds, pt->unstable, (double)lead, (double)pt->turn, pt->type == CONT_POINT_REGULAR ? "" : "  ", pt->type == CONT_POINT_REGULAR ? "" : ContinuationPointTypes[pt->type]));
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
  PetscCheck(!IOInterrupted(), PETSC_COMM_SELF, PETSC_ERR_SIG, "interrupted by %s: %s holds the branch's %" PetscInt_FMT " points so far (go on with -cont_restart %s:%" PetscInt_FMT ")", IOSignalName(IOInterrupted()), c->out[0] ? c->out : "(no file)", c->npts, c->out, c->npts - 1);
  PetscFunctionReturn(0);
}

/* The second null vector (z, 1) of [D F^p - I, dF/dlambda] at a branch point y, with z W-orthogonal to the +1
   eigenvector v: [D F^p - I, v; v^T W, 0] (z, nu) = (-dF/dlambda, 0), a bordered system that stays regular at the
   point where the one with border e_lambda (Tangent) is singular (z is fixed there only up to multiples of v, and
   GMRES returns any of them). The shell Jacobian is reused with v in the column of dF/dlambda. */
static PetscErrorCode SecondNullVector(Continuation c, const PetscReal y[], const PetscReal v[], PetscReal zd[], PetscBool *ok)
{
  KSPConvergedReason reason;
  const PetscScalar *z;
  PetscScalar       *e;
  PetscReal         *flam;

  PetscFunctionBeginUser;
  PetscCall(Linearize(c, y));
  PetscCall(PetscMalloc1(c->m, &flam));
  PetscCall(PetscArraycpy(flam, c->flam, c->m));
  PetscCall(PetscArraycpy(c->flam, v, c->m));
  for (PetscInt k = 0; k < c->m; k++) c->border[k] = v[k];
  c->border[c->m] = 0;
  PetscCall(VecGetArrayWrite(c->E, &e));
  for (PetscInt k = 0; k < c->m; k++) e[k] = -flam[k];
  e[c->m] = 0;
  PetscCall(VecRestoreArrayWrite(c->E, &e));
  PetscCall(KSPSetOperators(c->ksp, c->J, c->J));
  PetscCall(KSPSolve(c->ksp, c->E, c->Z));
  PetscCall(KSPGetConvergedReason(c->ksp, &reason));
  PetscCall(PetscArraycpy(c->flam, flam, c->m)); /* the linearisation at y is dF/dlambda's again */
  PetscCall(PetscFree(flam));
  *ok = (PetscBool)(reason > 0);
  if (!*ok) {
    PetscCall(PetscInfo(c->snes, "second null vector solve failed at mu = %g: %s\n", (double)PetscExpReal(y[c->m]), KSPConvergedReasons[reason]));
    PetscFunctionReturn(0);
  }
  PetscCall(VecGetArrayRead(c->Z, &z));
  for (PetscInt k = 0; k < c->m; k++) zd[k] = z[k];
  zd[c->m] = 1;
  PetscCall(VecRestoreArrayRead(c->Z, &z));
  PetscFunctionReturn(0);
}

/* Queues the branch that leaves the located point y (tangent t of the branch it is on, critical vector v) of type BP or
   PD, as the next start: from Locate(), or from a restart at a located point (-cont_restart FILE:K -cont_switch). The
   point is the last one appended (its parent), on strobe slot c->cur. */
static PetscErrorCode QueueSwitch(Continuation c, ContinuationPointType type, const PetscReal y[], const PetscReal t[], const PetscReal v[])
{
  PetscReal *w, *pd, tw, pn;
  PetscBool  okz = PETSC_TRUE;

  PetscFunctionBeginUser;
  /* BP -> a branch of period p, PD -> of period 2p (its strobe made when it is run).
     The first step off the point predicts along the new branch's direction pd and corrects with pd's part
     W-orthogonal to this branch's tangent t as border (amplitude fixed, lambda free, RunBranch): the old branch
     meets that hyperplane only at distance ~sqrt(step), and neither the side of the bifurcation nor a normal-form
     coefficient is needed.
     BP: the two branches' tangents span the null space of [D F^p - I, dF/dlambda] there: (v, 0) with v the +1
     eigenvector, and (z, 1) with (D F^p - I) z = -dF/dlambda. pd = (v, 0) unless t itself is nearly along it
     (this branch leaves the point along v, as a buckled branch crosses the straight one at a pitchfork); then
     pd = (z, 1) with z W-orthogonal to v (SecondNullVector).
     PD: on the doubled map (F^p applied twice, StrobeSetLegs) the -1 eigenvector v of D F^p has multiplier +1 and
     the period-2p orbits x* +- a v meet the period-p orbit in a pitchfork: the period-2p branch leaves along
     pd = (v, 0) (lambda moves only at second order in a), which need not be W-orthogonal to t (on the N = 32
     test branch, cont_pd_run with -info, |(v, 0) - proj_t| = 0.25 |v|: v is 97 % along t, so a predictor along the
     projection starts on the old branch). */
  PetscCall(PetscMalloc2(c->m + 1, &w, c->m + 1, &pd));
  for (PetscInt k = 0; k < c->m; k++) pd[k] = v[k];
  pd[c->m] = 0;
  pn = PetscSqrtReal(WDot(c, pd, pd));
  tw = PetscSqrtReal(PetscMax(pn * pn - PetscSqr(WDot(c, pd, t)), 0)) / pn; /* |(v, 0) - proj_t| / |v| */
  PetscCall(PetscInfo(c->snes, "%s at mu = %g: |(v, 0) - proj_t| = %g |v|\n", ContinuationPointTypes[type], (double)PetscExpReal(y[c->m]), (double)tw));
  if (type == CONT_POINT_BP && tw < 0.5) {
    PetscCall(PetscInfo(c->snes, "branch point at mu = %g: this branch leaves along the +1 eigenvector; switching along (z, 1)\n", (double)PetscExpReal(y[c->m])));
    PetscCall(SecondNullVector(c, y, v, pd, &okz));
    pn = PetscSqrtReal(WDot(c, pd, pd));
  }
  for (PetscInt k = 0; k <= c->m; k++) w[k] = pd[k];
  tw = WDot(c, w, t);
  for (PetscInt k = 0; k <= c->m; k++) w[k] -= tw * t[k];
  tw = okz ? PetscSqrtReal(WDot(c, w, w)) : 0;
  if (tw > 1e-3 * pn) {
    Start *st;
    for (PetscInt k = 0; k <= c->m; k++) w[k] /= tw;
    PetscCall(PushStart(c, type == CONT_POINT_BP ? c->cur : -1, c->npts - 1, y, w, c->switch_ds, 1, type, &st));
    st->slot_parent = c->cur;
    PetscCall(PetscMalloc1(c->m + 1, &st->pred));
    for (PetscInt k = 0; k <= c->m; k++) st->pred[k] = pd[k] / pn;
  } else PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: no direction off the %s at mu = %g (%s); not switched\n", ContinuationPointTypes[type], (double)PetscExpReal(y[c->m]), okz ? "the new direction lies along the branch's tangent" : "the bordered solve for the second null vector failed"));
  PetscCall(PetscFree2(w, pd));
  PetscFunctionReturn(0);
}

/* Regula falsi (Illinois) along the arclength from point 0 (y0, t0) towards point 1 at s1 on the test function of
   the given type; every trial is a corrected orbit with its multipliers (and tangent, for folds). */
static PetscErrorCode Locate(Continuation c, ContinuationPointType type, const PetscReal y0[], const PetscReal t0[], const ContinuationPoint *p0, PetscReal s1, const ContinuationPoint *p1, const PetscReal t1[], const PetscReal d[], const PetscReal b[])
{
  PetscReal         slo = 0, shi = s1, glo, ghi, g = 0, *y, *t, *v, *yb, *tb, snext = -1;
  PetscInt          idx, side = 0, its = 0;
  ContinuationPoint pt = {0}, best = {0};
  PetscBool         ok = PETSC_FALSE, have = PETSC_FALSE;

  PetscFunctionBeginUser;
  PetscCall(PetscMalloc5(c->m + 1, &y, c->m + 1, &t, c->m, &v, c->m + 1, &yb, c->m + 1, &tb));
  if (type == CONT_POINT_FOLD) glo = t0[c->m], ghi = t1[c->m];
  else {
    PetscCall(ContinuationTestFunction(p0, p1, p0, type, &glo, &idx));
    PetscCall(ContinuationTestFunction(p0, p1, p1, type, &ghi, &idx));
    if ((glo > 0) == (ghi > 0) || idx < 0) { /* the counts changed, the test function did not: nothing to locate */
      if (c->monitor) PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: the multiplier counts between mu = %.6e and %.6e suggest a %s, but its test function keeps its sign (%.3e, %.3e): not located\n", (double)p0->mu, (double)p1->mu, ContinuationPointTypes[type], (double)glo, (double)ghi));
      PetscCall(PetscFree5(y, t, v, yb, tb));
      PetscFunctionReturn(0);
    }
  }
  /* one line per trial under -cont_monitor: at N = 256 a trial (corrector and multipliers) takes 10-30 minutes */
  if (c->monitor) PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: locating the %s between mu = %.6e and %.6e (test function %.3e, %.3e)\n", ContinuationPointTypes[type], (double)p0->mu, (double)p1->mu, (double)glo, (double)ghi));
  for (PetscInt it = 0, bad = 0; it < 12; it++) {
    PetscReal s = snext >= 0 ? snext : shi - ghi * (shi - slo) / (ghi - glo);
    snext       = -1;
    if (!(s > PetscMin(slo, shi) && s < PetscMax(slo, shi))) s = 0.5 * (slo + shi);
    const char *why = NULL;
    PetscCall(Correct(c, y0, d, s, b, c->max_corr, y, &its, &ok));
    if (!ok) why = c->refusal;
    if (ok) PetscCall(Tangent(c, y, t0, t, &ok));
    if (!ok && !why) why = "the tangent solve failed";
    /* a trial on another branch (at a branch point both meet): its tangent has turned away; retry nearer point 0 */
    if (ok && WDot(c, t, t0) < c->min_cos) ok = PETSC_FALSE, why = "its tangent turned away (another branch)";
    if (!ok) {
      if (c->monitor) PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont:   trial %" PetscInt_FMT " at mu = %.6e refused: %s\n", it, (double)PetscExpReal(y[c->m]), why[0] ? why : "the corrector failed"));
      if (++bad > 3) break;
      snext = 0.5 * (slo + s);
      continue;
    }
    PetscCall(Evaluate(c, y, &pt));
    pt.newton = its;
    pt.type   = type;
    if (type == CONT_POINT_FOLD) g = t[c->m];
    else {
      PetscCall(ContinuationTestFunction(p0, p1, &pt, type, &g, &idx));
      if (idx < 0) break;
    }
    if (c->monitor) PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont:   trial %" PetscInt_FMT " at mu = %.6e: test function %.3e (Newton %" PetscInt_FMT ")\n", it, (double)pt.mu, (double)g, its));
    if (!have || PetscAbsReal(g) < PetscAbsReal(best.test)) { /* keep the best trial, with its critical vector */
      have      = PETSC_TRUE;
      best      = pt;
      best.test = g;
      PetscCall(PetscArraycpy(yb, y, c->m + 1));
      PetscCall(PetscArraycpy(tb, t, c->m + 1));
      PetscCall(PetscArrayzero(v, c->m));
      if (type == CONT_POINT_FOLD) {
        for (PetscInt k = 0; k < c->m; k++) v[k] = t[k];
      } else if (c->stab_on) { /* the eigenvector of the critical multiplier (real part for a complex pair) */
        const PetscReal *vec;
        PetscCall(StabilityGetVector(c->br[c->cur].stab, idx, &vec));
        PetscCall(PetscArraycpy(v, vec, c->m));
      }
    }
    if (PetscAbsReal(g) <= c->loc_tol || PetscAbsReal(shi - slo) < 1e-8 * PetscAbsReal(s1)) break;
    if ((g > 0) == (glo > 0)) {
      slo = s, glo = g;
      if (side == -1) ghi /= 2;
      side = -1;
    } else {
      shi = s, ghi = g;
      if (side == 1) glo /= 2;
      side = 1;
    }
  }
  if (have) {
    pt    = best;
    pt.ds = 0;
    if (c->monitor && PetscAbsReal(best.test) > c->loc_tol) /* the locator stopped (refused trials or 12 of them) short of its tolerance */
      PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: the %s is located only to a test function of %.2e (-cont_locate_tol %g): the best of the trials is kept\n", ContinuationPointTypes[type], (double)PetscAbsReal(best.test), (double)c->loc_tol));
    PetscCall(PetscArraycpy(y, yb, c->m + 1));
    PetscCall(PetscArraycpy(t, tb, c->m + 1));
    PetscCall(AppendPoint(c, &pt, y, t, v));
    if (c->do_switch && (type == CONT_POINT_PD || type == CONT_POINT_BP) && c->nstarts < c->max_branches) PetscCall(QueueSwitch(c, type, y, t, v));
  } else PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: a %s between mu = %g and %g could not be located (corrector failed or the multiplier left the computed set)\n", ContinuationPointTypes[type], (double)p0->mu, (double)p1->mu));
  PetscCall(PetscFree5(y, t, v, yb, tb));
  PetscFunctionReturn(0);
}

/* The slot of the period-2p branch that leaves a period doubling: its own strobe (and stability) for F^2p, on the same
   integrator and unknowns. */
static PetscErrorCode AddDoubledBranch(Continuation c, Start *st)
{
  Branch *b;

  PetscFunctionBeginUser;
  PetscCheck(c->nbr < CONT_MAX_BRANCH, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "at most %d branches", CONT_MAX_BRANCH);
  b = &c->br[c->nbr];
  PetscCall(StrobeCreate(c->integ, &b->strobe));
  PetscCall(StrobeSetFDType(b->strobe, STROBE_FD_CENTRAL)); /* correctors next to bifurcations (StrobeSetFDType) */
  PetscCall(StrobeSetPeriods(b->strobe, 2 * c->br[st->slot_parent].p));
  PetscCall(StrobeSetFromOptions(b->strobe));
  {
    PetscInt lp;
    PetscCall(StrobeGetLegs(c->br[st->slot_parent].strobe, &lp));
    PetscCall(StrobeSetLegs(b->strobe, 2 * lp)); /* the parent's map applied twice, the map whose pitchfork the doubling is (after the options: -orbit_legs is the first branch's) */
  }
  b->p     = 2 * c->br[st->slot_parent].p;
  b->half  = st->slot_parent;
  PetscCall(BranchSetUp(c, b));
  st->branch = c->nbr++;
  PetscFunctionReturn(0);
}

/* |F^p(x) - x| / max(|x|, 1) on the branch in slot `slot`: how far x is from being a fixed point of that branch's map
   (a period-2p orbit from a period doubling must not be one of the period-p map). */
static PetscErrorCode FixedPointDefect(Continuation c, PetscInt slot, const PetscReal y[], PetscReal *defect)
{
  PetscInt  cur = c->cur;
  PetscReal d = 0, xn = 0;

  PetscFunctionBeginUser;
  c->cur = slot;
  PetscCall(SetLambda(c, y[c->m]));
  PetscCall(StrobeApply(CurStrobe(c), y, c->tmp2));
  for (PetscInt k = 0; k < c->m; k++) d += PetscSqr(c->tmp2[k] - y[k]), xn += y[k] * y[k];
  *defect      = PetscSqrtReal(d) / PetscMax(PetscSqrtReal(xn), 1);
  c->cur       = cur;
  c->lin_valid = PETSC_FALSE;
  PetscFunctionReturn(0);
}

/* Whether y (unit tangent t) lies on the segment from (xa, la) to (xb, lb): within 2 % of its length (W-norm) and
   parallel to it (|cos| >= 0.9: a branch that only crosses another, at a branch point, goes on). a, ab: work, m + 1. */
static PetscBool OnSegment(Continuation c, const PetscReal y[], const PetscReal t[], const PetscReal xa[], PetscReal la, const PetscReal xb[], PetscReal lb, PetscReal a[], PetscReal ab[])
{
  const PetscInt m = c->m;
  PetscReal      l2, u;

  for (PetscInt k = 0; k < m; k++) a[k] = y[k] - xa[k], ab[k] = xb[k] - xa[k];
  a[m]  = y[m] - la;
  ab[m] = lb - la;
  l2    = WDot(c, ab, ab);
  if (l2 <= 0) return PETSC_FALSE;
  u = PetscMin(PetscMax(WDot(c, a, ab) / l2, 0), 1);
  for (PetscInt k = 0; k <= m; k++) a[k] -= u * ab[k];
  return (PetscBool)(WDot(c, a, a) <= PetscSqr(0.02) * l2 && PetscAbsReal(WDot(c, t, ab)) >= 0.9 * PetscSqrtReal(l2 * WDot(c, t, t)));
}

/* Whether the point y with unit tangent t runs along a branch of the same period and map computed earlier: in this
   run (another label; when run is set) or in a -cont_known file. A branch switched onto at one branch point often
   comes back through another (the buckled branch that leaves the straight one at one branch point and returns
   through the next): it would then re-trace the other's points. *seg: the segment's first point (-1: none), *file:
   the -cont_known file it is in (-1: this run). */
static PetscErrorCode JoinsBranch(Continuation c, const PetscReal y[], const PetscReal t[], PetscInt period, PetscInt legs, PetscBool run, PetscInt *seg, PetscInt *file)
{
  const PetscInt m = c->m;
  PetscReal     *a, *ab;

  PetscFunctionBeginUser;
  *seg = *file = -1;
  PetscCall(PetscMalloc2(m + 1, &a, m + 1, &ab));
  for (PetscInt i = 0; run && i + 1 < c->npts && *seg < 0; i++) {
    const ContinuationPoint *p = &c->pts[i], *q = &c->pts[i + 1];
    if (p->branch == c->label || q->branch != p->branch || p->period != period || p->legs != legs) continue;
    if (OnSegment(c, y, t, &c->px[i * m], PetscLogReal(p->mu), &c->px[(i + 1) * m], PetscLogReal(q->mu), a, ab)) *seg = i;
  }
  for (PetscInt i = 0; i + 1 < c->nknown && *seg < 0; i++) {
    const PetscReal *p = &c->ktab[5 * i], *q = &c->ktab[5 * (i + 1)];
    if (p[0] != q[0] || p[1] != q[1] || (PetscInt)p[2] != period || (PetscInt)p[3] != legs) continue;
    if (OnSegment(c, y, t, &c->kx[i * m], p[4], &c->kx[(i + 1) * m], q[4], a, ab)) *seg = i, *file = (PetscInt)p[0];
  }
  PetscCall(PetscFree2(a, ab));
  PetscFunctionReturn(0);
}

/* -cont_known: the points of earlier branch files, for JoinsBranch (same unknowns as this run). */
static PetscErrorCode ReadKnown(Continuation c, PetscInt nf, char *files[])
{
  PetscFunctionBeginUser;
  for (PetscInt f = 0; f < nf; f++) {
    PetscInt   rows, cols, r2, c2;
    PetscReal *tab, *x;
    IOCallOption("-cont_known", IOReadTable(files[f], "/branch", "points", &rows, &cols, &tab));
    PetscCheck(cols >= 13 && cols <= 15, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "-cont_known %s: /branch/points has %" PetscInt_FMT " columns, expected 15 (or 13, 14: older files)", files[f], cols);
    IOCallOption("-cont_known", IOReadTable(files[f], "/branch", "x", &r2, &c2, &x));
    PetscCheck(c2 == c->m && r2 == rows, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "-cont_known %s: the file's orbits have %" PetscInt_FMT " unknowns, this run %" PetscInt_FMT ": pass the file's -N/-orbit_space", files[f], c2, c->m);
    PetscCall(PetscRealloc(sizeof(PetscReal) * 5 * (c->nknown + rows), &c->ktab));
    PetscCall(PetscRealloc(sizeof(PetscReal) * c->m * (c->nknown + rows), &c->kx));
    for (PetscInt i = 0; i < rows; i++) {
      PetscReal *k = &c->ktab[5 * (c->nknown + i)];
      k[0] = f, k[1] = tab[i * cols], k[2] = tab[i * cols + 1], k[3] = cols > 13 ? tab[i * cols + 13] : 1, k[4] = PetscLogReal(tab[i * cols + 3]);
    }
    PetscCall(PetscArraycpy(&c->kx[c->nknown * c->m], x, rows * c->m));
    c->nknown += rows;
    PetscCall(PetscStrncpy(c->knames[f], files[f], sizeof(c->knames[f])));
    PetscCall(PetscFree(tab));
    PetscCall(PetscFree(x));
  }
  PetscFunctionReturn(0);
}

static PetscErrorCode RunBranch(Continuation c, Start *st)
{
  const PetscInt    m = c->m;
  PetscReal        *y, *t, *yn, *tn, *d, *b, ds = st->ds, defect;
  ContinuationPoint p0 = {0}, p1 = {0};
  PetscInt          its;
  PetscBool         ok;
  PetscScalar      *a;

  PetscFunctionBeginUser;
  c->cur   = st->branch;
  c->label = c->nlabels++;
  PetscCall(StrobeResetDerivativeStep(CurStrobe(c))); /* a refinement (RefineProducts) holds for the branch it was made on */
  PetscCall(PetscMalloc6(m + 1, &y, m + 1, &t, m + 1, &yn, m + 1, &tn, m + 1, &d, m + 1, &b));
  PetscCall(PetscArraycpy(y, st->y, m + 1));
  c->lin_valid = PETSC_FALSE;
  if (st->pt.nmult > 0 || st->from == CONT_POINT_START) { /* a restart carries its point; a fresh start is evaluated */
    PetscCall(PetscArraycpy(t, st->t ? st->t : y, m + 1));
    if (!st->t) {
      PetscCall(PetscArrayzero(b, m + 1));
      b[m] = 1;
      PetscCall(Tangent(c, y, b, t, &ok));
      PetscCheck(ok, PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED, "continuation: no tangent at the start (mu = %g): the bordered Jacobian is singular there (a fold in mu?); start at another mu", (double)PetscExpReal(y[m]));
    }
    for (PetscInt k = 0; k <= m; k++) t[k] *= st->dir; /* a restart's tangent is the file's: -1 (-cont_reverse) goes back along it */
    if (st->pt.period > 0 && (st->pt.nmult > 0 || !c->stab_on)) { /* a restart with what it needs */
      p0 = st->pt;
      if (PetscIsNanReal(p0.turn)) PetscCall(MeasureTurn(c, y, &p0.turn)); /* a file from before the turn column */
    }
    else if (st->pt.period > 0) { /* a restart from a run without multipliers: compute them */
      PetscCall(Evaluate(c, y, &p0));
      p0.residual = st->pt.residual;
      p0.newton   = st->pt.newton;
      p0.turn     = st->pt.turn; /* Evaluate() reads the turn of a corrector that did not run */
      if (PetscIsNanReal(p0.turn)) PetscCall(MeasureTurn(c, y, &p0.turn));
    } else {
      PetscCall(PetscArraycpy(c->ypred, y, m + 1));
      PetscCall(VecGetArrayWrite(c->Y, &a));
      PetscCall(PetscArraycpy(a, y, m + 1));
      PetscCall(VecRestoreArrayWrite(c->Y, &a));
      c->trial_failures = 0;
      PetscCall(FormFunction(c->snes, c->Y, c->G, c)); /* the start's residual */
      PetscCheck(!c->trial_failures, PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED, "continuation: the map cannot be evaluated at the start (mu = %g): %s", (double)PetscExpReal(y[m]), c->trial_failure);
      PetscCall(Evaluate(c, y, &p0));
      p0.newton = 0;
    }
    p0.type = CONT_POINT_START;
    p0.ds   = ds;
    PetscCall(AppendPoint(c, &p0, y, t, NULL));
  } else {
    /* a switch (branch point or period doubling): the first step along the new direction, corrected with it as
       border (amplitude fixed, lambda free); on failure the step is halved down to -cont_ds_min, then the opposite
       direction is tried (both halves of the new branch leave the point; off a period doubling they are the two
       phases of one period-2p orbit). A period-2p point must not be a period-p orbit (FixedPointDefect: the
       period-p orbit solves F^2p too). If neither direction converges the new branch is reported lost and the run
       goes on with its other starts. */
    const PetscReal ds0 = ds;

    ok                  = PETSC_FALSE;
    for (PetscInt sgn = 1; sgn >= -1 && !ok; sgn -= 2) {
      for (ds = ds0; ds >= c->ds_min; ds *= 0.5) {
        for (PetscInt k = 0; k <= m; k++) b[k] = sgn * st->t[k], d[k] = sgn * st->pred[k];
        PetscCall(Correct(c, y, d, ds, b, 1, yn, &its, &ok)); /* off a branch point the predicted direction is only approximate: the old bound */
        if (ok) {
          PetscCall(Tangent(c, yn, b, t, &ok));
          if (!ok) PetscCall(PetscStrcpy(c->refusal, "the tangent solve failed"));
        }
        if (ok && st->from == CONT_POINT_PD) {
          PetscReal dx = 0, xn = 0;
          for (PetscInt k = 0; k < m; k++) dx += PetscSqr(yn[k] - y[k]), xn += yn[k] * yn[k];
          dx = PetscSqrtReal(dx) / PetscMax(PetscSqrtReal(xn), 1);
          PetscCall(FixedPointDefect(c, st->slot_parent, yn, &defect));
          ok = (PetscBool)(defect > 0.5 * dx); /* F^p flips the offset along v: |F^p(x) - x| ~ 2 |x - x*| on the new branch, ~ 0 on the old */
          if (!ok) PetscCall(PetscSNPrintf(c->refusal, sizeof(c->refusal), "landed on the period-%" PetscInt_FMT " orbit", c->br[st->slot_parent].p));
          PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: period-%" PetscInt_FMT " point at mu = %.6e, |F^%" PetscInt_FMT "(x) - x| = %.3e |x|: %s\n", c->br[c->cur].p, (double)PetscExpReal(yn[m]), c->br[st->slot_parent].p, (double)defect, ok ? "not a period-p orbit" : "the period-p orbit again, refused"));
        }
        if (ok) break; /* ds: the step that converged */
        if (c->monitor) PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: first step %.3e off the %s at mu = %.6e (direction %+d) refused (corrector %" PetscInt_FMT " its, %s); %s\n", (double)ds, ContinuationPointTypes[st->from], (double)PetscExpReal(y[m]), (int)sgn, its, c->refusal, 0.5 * ds >= c->ds_min ? "halved" : "next direction"));
      }
    }
    if (!ok) {
      c->nlost++;
      c->nlabels--; /* no point carries this branch's label */
      PetscCall(PetscPrintf(PETSC_COMM_SELF, "continuation: the branch from the %s at mu = %g is LOST: the corrector failed on its first step in both directions down to -cont_ds_min %g; try another -cont_switch_ds or -cont_ds_min\n", ContinuationPointTypes[st->from], (double)PetscExpReal(y[m]), (double)c->ds_min));
      PetscCall(PetscFree6(y, t, yn, tn, d, b));
      PetscFunctionReturn(0);
    }
    PetscCall(PetscArraycpy(y, yn, m + 1));
    PetscCall(Evaluate(c, y, &p0));
    p0.newton = its;
    p0.type   = CONT_POINT_START;
    p0.ds     = ds;
    PetscCall(AppendPoint(c, &p0, y, t, NULL));
  }
  for (PetscInt step = 0; step < c->max_steps; step++) {
    PetscReal cosang;
    /* predict, correct, check the turn of the tangent; halve the step on failure; then the multipliers at the new point:
       a step across more than one change of stability is halved too, so that each special point has a bracket of its
       own (on the N = 64 straight branch one step of 0.2 took a complex pair out and another one into two reals: the
       counts alone could not tell); at most 4 such halvings a step (each costs a stability solve) */
    for (PetscInt refine = 0;; refine++) {
      for (;;) {
        cosang = 1;
        if (c->type == CONT_ARCLENGTH) {
          PetscCall(PetscArraycpy(d, t, m + 1));
          PetscCall(PetscArraycpy(b, t, m + 1));
        } else {
          PetscCheck(PetscAbsReal(t[m]) > 1e-3, PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED, "continuation: the branch turns (a fold) at mu = %g: natural-parameter continuation cannot pass it; use -cont_type arclength", (double)PetscExpReal(y[m]));
          for (PetscInt k = 0; k <= m; k++) d[k] = t[k] / PetscAbsReal(t[m]);
          PetscCall(PetscArrayzero(b, m + 1));
          b[m] = 1;
        }
        PetscCall(Correct(c, y, d, ds, b, c->max_corr, yn, &its, &ok));
        if (ok) {
          PetscCall(Tangent(c, yn, t, tn, &ok));
          if (!ok && c->type == CONT_ARCLENGTH) {
            /* the corrected point stands; only its tangent solve failed (GMRES broke down on the N = 64 period-2 branch
               past its fold, true residual 0.24, at every step): the secant from the last point is the tangent then, a
               first-order approximation that serves as predictor and border alike */
            PetscReal nrm;
            for (PetscInt k = 0; k <= m; k++) tn[k] = yn[k] - y[k];
            nrm = PetscSqrtReal(WDot(c, tn, tn));
            if (WDot(c, tn, t) < 0) nrm = -nrm;
            for (PetscInt k = 0; k <= m && nrm != 0; k++) tn[k] /= nrm;
            ok = (PetscBool)(nrm != 0);
            if (ok && c->monitor) PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: the tangent solve at mu = %.6e failed; the secant from the last point is its tangent\n", (double)PetscExpReal(yn[m])));
          }
          if (!ok) PetscCall(PetscStrcpy(c->refusal, "the tangent solve failed"));
        }
        if (ok) {
          cosang = WDot(c, tn, t);
          if (c->type == CONT_NATURAL) cosang = 1;
          ok = (PetscBool)(cosang >= c->min_cos);
          if (!ok) PetscCall(PetscSNPrintf(c->refusal, sizeof(c->refusal), "tangent turned too fast: cos %.3f < -cont_min_cos %g", (double)cosang, (double)c->min_cos));
        }
        if (ok && c->br[c->cur].half >= 0) { /* a period-2p branch must not fall back onto the period-p orbit (a solution too) */
          PetscCall(FixedPointDefect(c, c->br[c->cur].half, yn, &defect));
          ok = (PetscBool)(defect > 100 * c->rtol);
          if (!ok) PetscCall(PetscSNPrintf(c->refusal, sizeof(c->refusal), "landed on the period-%" PetscInt_FMT " orbit", c->br[c->br[c->cur].half].p));
          if (!ok) PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: step %.3e from mu = %.6e lands on a period-%" PetscInt_FMT " orbit (|F^%" PetscInt_FMT "(x) - x| = %.2e |x|); halved\n", (double)ds, (double)PetscExpReal(y[m]), c->br[c->br[c->cur].half].p, c->br[c->br[c->cur].half].p, (double)defect));
        }
        if (ok) break;
        if (c->monitor) PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: step %.3e from mu = %.6e refused (corrector %" PetscInt_FMT " its, %s); halved\n", (double)ds, (double)PetscExpReal(y[m]), its, c->refusal));
        ds *= 0.5;
        if (ds < c->ds_min) break;
      }
      if (!ok) break;
      PetscCall(Evaluate(c, yn, &p1));
      p1.newton = its;
      p1.type   = CONT_POINT_REGULAR;
      if (c->stab_on && refine < 4 && 0.5 * ds >= c->ds_min) {
        PetscBool one;
        PetscCall(ContinuationStepResolved(&p0, &p1, &one));
        if (!one) {
          if (c->monitor) PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: step %.3e from mu = %.6e refused (the multipliers outside the circle changed by more than one event: %" PetscInt_FMT " -> %" PetscInt_FMT " unstable); halved\n", (double)ds, (double)PetscExpReal(y[m]), p0.unstable, p1.unstable));
          ds *= 0.5;
          continue;
        }
      }
      break;
    }
    if (!ok) { /* the branch ends here with a diagnosis; the points so far are in the file */
      c->nlost++;
      PetscCall(PetscPrintf(PETSC_COMM_SELF, "continuation: branch %" PetscInt_FMT " LOST at mu = %g: the step fell below -cont_ds_min %g (the last refusal: %s); lower -cont_ds_min, tighten -integ_ts_rtol or restart from the last point with another -cont_ds\n", c->cur, (double)PetscExpReal(y[m]), (double)c->ds_min, c->refusal));
      break;
    }
    /* special points between p0 and p1 */
    {
      PetscBool fold = (PetscBool)(c->type == CONT_ARCLENGTH && t[m] * tn[m] < 0), has[CONT_POINT_NS + 1];
      PetscCall(ContinuationCrossings(c->stab_on ? &p0 : NULL, c->stab_on ? &p1 : NULL, fold, has));
      for (PetscInt k = CONT_POINT_FOLD; k <= CONT_POINT_NS; k++)
        if (has[k]) PetscCall(Locate(c, (ContinuationPointType)k, y, t, &p0, ds, &p1, tn, d, b));
    }
    /* step size for the next step: grow on easy corrections, shrink on hard ones */
    if (its <= 2) ds = PetscMin(1.5 * ds, c->ds_max);
    else if (its >= 5) ds = PetscMax(0.6 * ds, c->ds_min);
    p1.ds = ds;
    if (p1.mu <= c->mu_min || p1.mu >= c->mu_max || step == c->max_steps - 1) p1.type = CONT_POINT_END;
    if (step > 0 && (st->from != CONT_POINT_START || c->nknown)) { /* a switched branch that reaches one computed already, or any that reaches a -cont_known one, stops there */
      PetscInt seg, file;
      PetscCall(JoinsBranch(c, yn, tn, p1.period, p1.legs, st->from != CONT_POINT_START, &seg, &file));
      if (seg >= 0) {
        p1.type = CONT_POINT_END;
        if (file < 0) PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: branch %" PetscInt_FMT " joins branch %" PetscInt_FMT " between its points %" PetscInt_FMT " and %" PetscInt_FMT " at mu = %.6e: stopped (computed already)\n", c->label, c->pts[seg].branch, seg, seg + 1, (double)p1.mu));
        else {
          PetscInt first = seg;
          while (first > 0 && c->ktab[5 * (first - 1)] == file) first--; /* point numbers within the file */
          PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: branch %" PetscInt_FMT " joins branch %d of %s between its points %" PetscInt_FMT " and %" PetscInt_FMT " at mu = %.6e: stopped (computed already)\n", c->label, (int)c->ktab[5 * seg + 1], c->knames[file], seg - first, seg - first + 1, (double)p1.mu));
        }
      }
    }
    PetscCall(AppendPoint(c, &p1, yn, tn, NULL));
    PetscCall(PetscArraycpy(y, yn, m + 1));
    PetscCall(PetscArraycpy(t, tn, m + 1));
    p0 = p1;
    if (p1.type == CONT_POINT_END) break;
  }
  PetscCall(PetscFree6(y, t, yn, tn, d, b));
  PetscFunctionReturn(0);
}

PetscErrorCode ContinuationRun(Continuation c)
{
  PetscFunctionBeginUser;
  PetscCheck(c->nstarts > 0, PETSC_COMM_SELF, PETSC_ERR_ORDER, "ContinuationRun(): no start (ContinuationSetStart or -cont_restart)");
  while (c->nrun < c->nstarts) {
    Start *st = &c->starts[c->nrun++];
    if (st->from == CONT_POINT_PD) PetscCall(AddDoubledBranch(c, st));
    if (st->from != CONT_POINT_START) PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: branch %" PetscInt_FMT " (period %" PetscInt_FMT ") from the %s of point %" PetscInt_FMT "\n", c->nlabels, c->br[st->branch].p, ContinuationPointTypes[st->from], st->parent));
    PetscCall(RunBranch(c, st));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode ContinuationGetLostCount(Continuation c, PetscInt *n)
{
  PetscFunctionBeginUser;
  *n = c->nlost;
  PetscFunctionReturn(0);
}

/* an orbit whose kappa_rms is below this is straight: the map error leaves ~1e-6 off the axes (3e-6 at a located
   point, N = 32, 70 degrees), while the buckled orbits next to a branch point have 1e-3 and more */
#define CONT_STRAIGHT_KAPPA 1e-4

/* The point reflection (x, y) -> (-x, -y) is a symmetry of the oscillating shear; on a filament it maps kappa(s) to
   -kappa(1 - s). Parity defects of a curvature vector k: *sym = |k + Rk| / |k| (0: point-symmetric) and *anti =
   |k - Rk| / |k| (0: the other parity), with (Rk)_i = k_{n-1-i}. */
static void Parity(PetscInt n, const PetscReal k[], PetscReal *sym, PetscReal *anti)
{
  PetscReal a = 0, b = 0, nk = 0;
  for (PetscInt i = 0; i < n; i++) {
    a += PetscSqr(k[i] + k[n - 1 - i]);
    b += PetscSqr(k[i] - k[n - 1 - i]);
    nk += k[i] * k[i];
  }
  *sym  = nk > 0 ? PetscSqrtReal(a / nk) : 0;
  *anti = nk > 0 ? PetscSqrtReal(b / nk) : 0;
}

/* Whether a special point's critical vector keeps or breaks its orbit's point symmetry (a fold or a transcritical
   crossing keeps it; a pitchfork, where a pair of mirror-image branches starts, breaks it), in curvature whatever the
   unknowns: through the bead positions, the vector's by a central difference (exact to rounding in curvature
   unknowns, where the positions are a function of kappa that the difference inverts). tools/branch_symmetry.py
   computes the same from a branch file. */
static PetscErrorCode ViewSymmetry(Continuation c, PetscInt i, PetscViewer v)
{
  const PetscInt  m = c->m;
  const PetscReal h = 1e-6, *x = c->px + i * m, *w = c->pv + i * m;
  PetscReal      *xs, *R, *k, *kp, *km, ks, ka, vs, va, wn = 0;
  PetscInt        N, dim, n;
  Strobe          s = c->br[0].strobe; /* x -> positions depends on the space only */

  PetscFunctionBeginUser;
  for (PetscInt j = 0; j < m; j++) wn += w[j] * w[j];
  if (wn == 0) PetscFunctionReturn(0); /* no critical vector stored (a fold without multipliers) */
  PetscCall(FilamentGetBeads(c->fil, &N, &dim));
  n = N - 2;
  PetscCall(PetscMalloc5(m, &xs, N * dim, &R, n, &k, n, &kp, n, &km));
  PetscCall(StrobeToPositions(s, x, R));
  PetscCall(FilamentCurvature(c->fil, R, k));
  for (PetscInt j = 0; j < m; j++) xs[j] = x[j] + h * w[j];
  PetscCall(StrobeToPositions(s, xs, R));
  PetscCall(FilamentCurvature(c->fil, R, kp));
  for (PetscInt j = 0; j < m; j++) xs[j] = x[j] - h * w[j];
  PetscCall(StrobeToPositions(s, xs, R));
  PetscCall(FilamentCurvature(c->fil, R, km));
  for (PetscInt j = 0; j < n; j++) kp[j] = (kp[j] - km[j]) / (2 * h);
  Parity(n, k, &ks, &ka);
  Parity(n, kp, &vs, &va);
  if (c->pts[i].kappa_rms < CONT_STRAIGHT_KAPPA) ks = 0; /* a straight orbit is symmetric; its map-error kappa has no parity */
  if (ks > 1e-3) PetscCall(PetscViewerASCIIPrintf(v, "    symmetry: the orbit is not point-symmetric (|k(s) + k(1-s)|/|k| = %.1e)\n", (double)ks));
  else if (vs <= 1e-3) PetscCall(PetscViewerASCIIPrintf(v, "    symmetry: the critical vector keeps the orbit's point symmetry (defects %.1e, %.1e)\n", (double)ks, (double)vs));
  else if (va <= 1e-3) PetscCall(PetscViewerASCIIPrintf(v, "    symmetry: the critical vector breaks the orbit's point symmetry (defects %.1e, %.1e): a symmetry-breaking bifurcation, mirror-image branches\n", (double)ks, (double)va));
  else PetscCall(PetscViewerASCIIPrintf(v, "    symmetry: the critical vector has no definite parity (%.1e, %.1e)\n", (double)vs, (double)va));
  PetscCall(PetscFree5(xs, R, k, kp, km));
  PetscFunctionReturn(0);
}

PetscErrorCode ContinuationView(Continuation c, PetscViewer v)
{
  PetscInt    nspecial = 0;
  StrobeSpace space;

  PetscFunctionBeginUser;
  PetscCall(StrobeGetSpace(c->br[0].strobe, &space));
  PetscCall(PetscViewerASCIIPrintf(v, "Continuation (%s in log mu, %" PetscInt_FMT " branch(es), %" PetscInt_FMT " points):\n", ContinuationTypes[c->type], c->nlabels, c->npts));
  for (PetscInt i = 0; i < c->npts; i++) {
    const ContinuationPoint *p = &c->pts[i];
    if (p->type < CONT_POINT_FOLD) continue;
    nspecial++;
    PetscCall(PetscViewerASCIIPrintf(v, "  %-16s branch %" PetscInt_FMT " (period %" PetscInt_FMT ")  mu = %.6e  kappa rms %.4e  test function %.2e\n", ContinuationPointTypes[p->type], p->branch, p->period, (double)p->mu, (double)p->kappa_rms, (double)p->test));
    if (p->type != CONT_POINT_NS) PetscCall(ViewSymmetry(c, i, v));
  }
  if (!nspecial) PetscCall(PetscViewerASCIIPrintf(v, "  no special points on the computed stretch\n"));
  for (PetscInt b = 0; b < c->nlabels; b++) {
    PetscInt  first = -1, last = -1, nst = 0, nun = 0;
    PetscReal turn = 0, kmax = 0;
    for (PetscInt i = 0; i < c->npts; i++)
      if (c->pts[i].branch == b && c->pts[i].type < CONT_POINT_FOLD) {
        if (first < 0) first = i;
        last = i;
        if (c->pts[i].unstable == 0) nst++;
        else if (c->pts[i].unstable > 0) nun++;
        if (PetscAbsReal(c->pts[i].turn) > turn) turn = PetscAbsReal(c->pts[i].turn); /* NaN (unknown) never counts */
        kmax = PetscMax(kmax, c->pts[i].kappa_rms);
      }
    if (first >= 0) PetscCall(PetscViewerASCIIPrintf(v, "  branch %" PetscInt_FMT " (period %" PetscInt_FMT "): mu %.4e .. %.4e, %" PetscInt_FMT " stable and %" PetscInt_FMT " unstable points\n", b, c->pts[first].period, (double)c->pts[first].mu, (double)c->pts[last].mu, nst, nun));
    if (first >= 0 && kmax < CONT_STRAIGHT_KAPPA) { /* the rod's orientation (mod 180 degrees) at its first point */
      PetscInt   N, dim;
      PetscReal *R, angle;
      PetscCall(FilamentGetBeads(c->fil, &N, &dim));
      PetscCall(PetscMalloc1(N * dim, &R));
      PetscCall(StrobeToPositions(c->br[0].strobe, c->px + first * c->m, R));
      PetscCall(FilamentOrientation(c->fil, R, &angle));
      angle *= 180 / PETSC_PI;
      angle -= 180 * PetscFloorReal(angle / 180);
      PetscCall(PetscFree(R));
      PetscCall(PetscViewerASCIIPrintf(v, "    note: a straight branch, the rod at %.4g degrees from x; straight rods at every orientation are orbits too, and they lose stability at other mu (README, Known limits; bench/straight_angles.sh)\n", (double)angle));
    }
    if (first >= 0 && space == STROBE_SPACE_CURVATURE && turn > STAB_TURN_TOL)
      PetscCall(PetscViewerASCIIPrintf(v, "    WARNING: its orbits turn by up to %.1e rad a map: they are fixed points of the curvature map, which resets the orientation every map, not periodic orbits of the filament, and their stability is the reset map's (src/stability.c); -orbit_space shape gives the filament's\n", (double)turn));
  }
  PetscFunctionReturn(0);
}

/* Schema (README "Output"): /branch/points (one row per point: branch, period, type, mu, kappa_rms, kappa_max,
   residual, unstable, stable, newton, ds, test, nmult, legs, turn), /branch/multipliers (2 * CONT_MAX_MULT per row, zero
   padded beyond nmult), /branch/x (orbit unknowns), /branch/tangents (m + 1), /branch/vectors (critical vectors),
   /branch/positions and /branch/curvature (first stroboscopic state of each orbit). */
PetscErrorCode ContinuationWrite(Continuation c, IOFile f)
{
  const PetscInt N = c->fil->N, dim = c->fil->dim, np = c->npts, m = c->m, nc = 15;
  PetscReal     *tab, *mult, *pos, *kap;
  StrobeSpace    space;

  PetscFunctionBeginUser;
  if (!np) PetscFunctionReturn(0);
  PetscCall(PetscCalloc4(np * nc, &tab, np * 2 * CONT_MAX_MULT, &mult, np * N * dim, &pos, np * (N - 2), &kap));
  for (PetscInt i = 0; i < np; i++) {
    const ContinuationPoint *p   = &c->pts[i];
    PetscReal               *row = &tab[i * nc];
    Strobe                   s   = c->br[0].strobe; /* x -> positions depends on the space only, not the period */
    row[0] = p->branch, row[1] = p->period, row[2] = p->type, row[3] = p->mu, row[4] = p->kappa_rms, row[5] = p->kappa_max, row[6] = p->residual;
    row[7] = p->unstable, row[8] = p->unstable == 0, row[9] = p->newton, row[10] = p->ds, row[11] = p->test, row[12] = p->nmult, row[13] = p->legs, row[14] = p->turn;
    for (PetscInt k = 0; k < 2 * p->nmult; k++) mult[i * 2 * CONT_MAX_MULT + k] = p->mult[k];
    PetscCall(StrobeToPositions(s, &c->px[i * m], &pos[i * N * dim]));
    PetscCall(FilamentCurvature(c->fil, &pos[i * N * dim], &kap[i * (N - 2)]));
  }
  PetscCall(StrobeGetSpace(c->br[0].strobe, &space));
  PetscCall(IOWriteTable(f, "/branch", "points", np, nc, 1, tab));
  PetscCall(IOWriteTable(f, "/branch", "multipliers", np, 2 * CONT_MAX_MULT, 1, mult));
  PetscCall(IOWriteTable(f, "/branch", "x", np, m, 1, c->px));
  PetscCall(IOWriteTable(f, "/branch", "tangents", np, m + 1, 1, c->pt));
  PetscCall(IOWriteTable(f, "/branch", "vectors", np, m, 1, c->pv));
  PetscCall(IOWriteTable(f, "/branch", "positions", np, N, dim, pos));
  PetscCall(IOWriteTable(f, "/branch", "curvature", np, N - 2, 1, kap));
  PetscCall(IOWriteFilament(f, "/branch", c->fil));
  PetscCall(IOWriteAttributeString(f, "/branch", "columns", "branch,period,type,mu,kappa_rms,kappa_max,residual,unstable,stable,newton,ds,test,nmult,legs,turn"));
  PetscCall(IOWriteAttributeString(f, "/branch", "types", "0 regular, 1 start, 2 end, 3 fold, 4 branch point, 5 period doubling, 6 Neimark-Sacker"));
  PetscCall(IOWriteAttributeString(f, "/branch", "space", StrobeSpaces[space]));
  PetscCall(IOWriteAttributeString(f, "/branch", "method", ContinuationTypes[c->type]));
  PetscCall(PetscFree4(tab, mult, pos, kap));
  PetscFunctionReturn(0);
}

/* Restart from row k of a branch file: the point, its tangent, next step and multipliers, so that the run goes
   on exactly as the one that wrote the file. */
PetscErrorCode ContinuationSetStartFromFile(Continuation c, const char *spec)
{
  char       path[PETSC_MAX_PATH_LEN], *colon;
  PetscInt   k = -1, rows, cols, r2, c2, nc;
  PetscReal *tab, *x, *t, *mult;
  Start     *st;

  PetscFunctionBeginUser;
  PetscCheck(c->Y, PETSC_COMM_SELF, PETSC_ERR_ORDER, "call ContinuationSetFromOptions() first");
  PetscCall(PetscStrncpy(path, spec, sizeof(path)));
  colon = strrchr(path, ':');
  if (colon) {
    char *end;
    k = (PetscInt)strtol(colon + 1, &end, 10);
    PetscCheck(*end == '\0' && end != colon + 1, PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG, "-cont_restart %s: must be <branch.h5>[:point]", spec);
    *colon = '\0';
  }
  PetscCall(IOReadTable(path, "/branch", "points", &rows, &cols, &tab));
  PetscCheck(cols >= 13 && cols <= 15, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "-cont_restart %s: /branch/points has %" PetscInt_FMT " columns, expected 15 (or 13, 14: older files without legs or turn)", spec, cols);
  nc = cols;
  PetscCheck(k >= -rows && k < rows, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-cont_restart %s: point %" PetscInt_FMT " out of range [-%" PetscInt_FMT ", %" PetscInt_FMT ")", spec, k, rows, rows);
  if (k < 0) k += rows;
  PetscCall(IOReadTable(path, "/branch", "x", &r2, &c2, &x));
  PetscCheck(c2 == c->m, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "-cont_restart %s: the file's orbits have %" PetscInt_FMT " unknowns, this run %" PetscInt_FMT ": pass the file's -N/-orbit_space", spec, c2, c->m);
  PetscCall(IOReadTable(path, "/branch", "tangents", &r2, &c2, &t));
  PetscCall(IOReadTable(path, "/branch", "multipliers", &r2, &c2, &mult));
  {
    const PetscReal *row = &tab[k * nc];
    PetscCheck((PetscInt)row[1] == c->br[0].p, PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP, "-cont_restart %s: point %" PetscInt_FMT " is on a period-%d branch; pass -p %d", spec, k, (int)row[1], (int)row[1]);
    const ContinuationPointType type = (ContinuationPointType)(int)row[2];
    const PetscBool             located = (PetscBool)(row[10] <= 0), sw = (PetscBool)(located && (type == CONT_POINT_BP || type == CONT_POINT_PD));
    PetscCheck(!located || (sw && c->do_switch), PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG, "-cont_restart %s: point %" PetscInt_FMT " is a located %s, not a continuation step: restart from a regular point%s", spec, k, ContinuationPointTypes[type], sw ? ", or pass -cont_switch to follow the branch that leaves it" : "");
    ContinuationPoint pt = {0};
    pt.period = (PetscInt)row[1], pt.mu = row[3], pt.kappa_rms = row[4], pt.kappa_max = row[5], pt.residual = row[6];
    pt.unstable = (PetscInt)row[7], pt.newton = (PetscInt)row[9], pt.ds = row[10], pt.test = row[11], pt.nmult = (PetscInt)row[12];
    for (PetscInt i = 0; i < 2 * pt.nmult; i++) pt.mult[i] = mult[k * c2 + i];
    pt.legs = nc > 13 ? (PetscInt)row[13] : 1;
    pt.turn = nc > 14 ? row[14] : (PetscReal)NAN;
    PetscCheck(pt.legs >= 1 && pt.period % pt.legs == 0, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "-cont_restart %s: point %" PetscInt_FMT " has legs %" PetscInt_FMT ", which does not divide its period %" PetscInt_FMT, spec, k, pt.legs, pt.period);
    PetscCall(StrobeSetLegs(c->br[0].strobe, pt.legs)); /* the same map as the branch's own (a period-2p branch from a doubling: the period-p map twice) */
    PetscCall(PetscArraycpy(c->tmp, &x[k * c->m], c->m));
    c->tmp[c->m] = PetscLogReal(row[3]);
    if (!sw) {
      PetscCall(PushStart(c, 0, -1, c->tmp, &t[k * (c->m + 1)], c->ds_set ? c->ds0 : row[10], c->reverse ? -1 : 1, CONT_POINT_START, &st));
      st->pt = pt;
    } else { /* the located point is this run's point 0, and the branch that leaves it the run's start */
      PetscReal *v, *y;
      PetscCall(IOReadTable(path, "/branch", "vectors", &r2, &c2, &v));
      PetscCheck(c2 == c->m, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "-cont_restart %s: /branch/vectors has %" PetscInt_FMT " columns, expected %" PetscInt_FMT, spec, c2, c->m);
      PetscCall(PetscMalloc1(c->m + 1, &y)); /* not c->tmp: the solves in QueueSwitch() use it */
      PetscCall(PetscArraycpy(y, c->tmp, c->m + 1));
      const PetscInt n0 = c->nstarts;
      pt.type           = type;
      pt.branch         = c->label = c->nlabels++;
      c->cur    = 0;
      PetscCall(AppendPoint(c, &pt, y, &t[k * (c->m + 1)], &v[k * c->m]));
      PetscCall(QueueSwitch(c, type, y, &t[k * (c->m + 1)], &v[k * c->m]));
      PetscCheck(c->nstarts == n0 + 1, PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG, "-cont_restart %s: no direction off the %s of point %" PetscInt_FMT, spec, ContinuationPointTypes[type], k);
      PetscCall(PetscFree(y));
      PetscCall(PetscFree(v));
    }
  }
  PetscCall(PetscFree(tab));
  PetscCall(PetscFree(x));
  PetscCall(PetscFree(t));
  PetscCall(PetscFree(mult));
  PetscFunctionReturn(0);
}

PetscErrorCode ContinuationDestroy(Continuation *cont)
{
  Continuation c = *cont;

  PetscFunctionBeginUser;
  if (!c) PetscFunctionReturn(0);
  for (PetscInt b = 0; b < c->nbr; b++) {
    PetscCall(StabilityDestroy(&c->br[b].stab));
    if (c->br[b].half >= 0) PetscCall(StrobeDestroy(&c->br[b].strobe));
  }
  for (PetscInt i = 0; i < c->nstarts; i++) {
    PetscCall(PetscFree(c->starts[i].y));
    PetscCall(PetscFree(c->starts[i].t));
    PetscCall(PetscFree(c->starts[i].pred));
  }
  PetscCall(SNESDestroy(&c->snes));
  PetscCall(MatDestroy(&c->J));
  PetscCall(VecDestroy(&c->Y));
  PetscCall(VecDestroy(&c->G));
  PetscCall(VecDestroy(&c->Z));
  PetscCall(VecDestroy(&c->E));
  PetscCall(VecDestroy(&c->Xm));
  PetscCall(PetscFree6(c->ypred, c->border, c->flam, c->ylin, c->tmp, c->tmp2));
  PetscCall(PetscFree4(c->pts, c->px, c->pt, c->pv));
  PetscCall(PetscFree(c->ktab));
  PetscCall(PetscFree(c->kx));
  PetscCall(PetscFree(c));
  *cont = NULL;
  PetscFunctionReturn(0);
}

/* For the programs' handling of SIGINT/SIGTERM (orbitcont_main.c): the corrector's SNES, whose KSP also serves the
   tangent solves, and the number of points written to the output so far. */
PetscErrorCode ContinuationGetSNES(Continuation c, SNES *snes)
{
  PetscFunctionBeginUser;
  *snes = c->snes;
  PetscFunctionReturn(0);
}

PetscErrorCode ContinuationGetPointCount(Continuation c, PetscInt *n)
{
  PetscFunctionBeginUser;
  *n = c->npts;
  PetscFunctionReturn(0);
}

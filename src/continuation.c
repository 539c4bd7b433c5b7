/* Continuation of periodic orbits in lambda = log(mu). Unknowns y = (x, lambda); the corrector is the Newton layer
   (newton.c: SNES prefix -cont_, matrix-free Jacobian, GMRES) on G(y) = (F^p(x; e^lambda) - x, b.W (y - y_pred))
   with the border b the last tangent (pseudo-arclength) or e_lambda (natural parameter), W = diag(1/m, ..., 1/m, 1)
   so that curvature (RMS) and lambda weigh alike. dF/dlambda is a central difference in lambda with the step
   sequence frozen, the same smooth-map device as D F^p v (strobe.c). Test functions on the multipliers and on the
   tangent locate special points by regula falsi along the arclength, with the orbit and its multipliers recomputed
   at every locator step.
   This file: the object's lifecycle (create, options, set-up, view, destroy) and the driver that runs the queued
   branch starts one after the other, each step by step. */
#include <private/continuationimpl.h>
#include <private/options.h>

const char *const ContinuationTypes[]      = {"arclength", "natural", "ContinuationType", "CONT_", NULL};
const char *const ContinuationPointTypes[] = {"regular",        "start",          "end",
                                              "fold",           "branch point",   "period doubling",
                                              "Neimark-Sacker", "ContinuationPointType", "CONT_POINT_", NULL};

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
  PetscCall(ContCorrectorCreate(c));
  *cont           = c;
  PetscFunctionReturn(0);
}

PetscErrorCode ContBranchSetUp(Continuation c, Branch *b)
{
  PetscFunctionBeginUser;
  if (c->stab_on && !b->stab) {
    PetscCall(StabilityCreate(b->strobe, &b->stab));
    PetscCall(StabilitySetFromOptions(b->stab));
    PetscCall(StabilitySetUp(b->stab));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode ContinuationSetFromOptions(Continuation c)
{
  PetscFunctionBeginUser;
  PetscCall(StrobeGetSize(c->br[0].strobe, &c->m));
  if (c->atol < 0) c->atol = 1e-10 * c->m;
  PetscOptionsBegin(PETSC_COMM_SELF, "cont_", "Continuation of orbit branches in log(mu)", "Continuation");
  PetscCall(OFOptionsEnum("-type",
                          "Continuation: pseudo-arclength in (curvature, log mu) or natural parameter (log mu)", "",
                          ContinuationTypes, (PetscEnum)c->type, (PetscEnum *)&c->type, NULL));
  PetscCall(OFOptionsReal("-ds",
                          "First step (weighted arclength; in log mu for -cont_type natural); with -cont_restart it "
                          "replaces the file's next step",
                          "", c->ds0, &c->ds0, &c->ds_set));
  PetscCall(
      OFOptionsReal("-ds_min", "Smallest step before the branch is given up (> 0)", "", c->ds_min, &c->ds_min, NULL));
  PetscCall(OFOptionsReal("-ds_max", "Largest step (>= -cont_ds_min)", "", c->ds_max, &c->ds_max, NULL));
  PetscCall(OFOptionsReal("-mu_min", "Stop below this mu (> 0)", "", c->mu_min, &c->mu_min, NULL));
  PetscCall(OFOptionsReal("-mu_max", "Stop above this mu (> -cont_mu_min)", "", c->mu_max, &c->mu_max, NULL));
  PetscCall(OFOptionsInt("-max_steps", "Steps per branch (>= 1)", "", c->max_steps, &c->max_steps, NULL));
  PetscCall(OFOptionsInt("-direction",
                         "Initial direction in mu: 1 (increasing) or -1; a restart goes on along the file's tangent "
                         "(see -cont_reverse)",
                         "", c->dir, &c->dir, NULL));
  PetscCall(
      OFOptionsReal("-rtol", "Corrector converged when |F^p(x) - x| <= rtol |x| (> 0)", "", c->rtol, &c->rtol, NULL));
  PetscCall(OFOptionsReal("-atol", "... or when |F^p(x) - x| <= atol (> 0; default 1e-10 times the number of unknowns)",
                          "", c->atol, &c->atol, NULL));
  PetscCall(OFOptionsInt("-max_newton", "Corrector iterations before the step is halved (>= 1)", "", c->max_newton,
                         &c->max_newton, NULL));
  PetscCall(OFOptionsReal("-fd_h", "Step in log mu of the central difference dF/dlog(mu) (in (0, 0.01])", "", c->fd_h,
                          &c->fd_h, NULL));
  PetscCall(OFOptionsReal("-min_cos", "Reject a step whose tangent turns by more than acos(min_cos) (in (0, 1))", "",
                          c->min_cos, &c->min_cos, NULL));
  PetscCall(OFOptionsReal("-max_correction",
                          "Reject a step whose corrector moves the point farther from the prediction than this "
                          "fraction of the step: it jumped to another branch (in (0, 1])",
                          "", c->max_corr, &c->max_corr, NULL));
  PetscCall(PetscOptionsBool("-stab", "Floquet multipliers at every point (needed for bifurcations other than folds)",
                             "", c->stab_on, &c->stab_on, NULL));
  PetscCall(OFOptionsReal("-locate_tol", "A special point is located when its test function is below this (> 0)", "",
                          c->loc_tol, &c->loc_tol, NULL));
  PetscCall(PetscOptionsBool("-reverse",
                             "With -cont_restart: go back along the file's tangent instead of on (the other side of a "
                             "branch point, say)",
                             "", c->reverse, &c->reverse, NULL));
  PetscCall(PetscOptionsBool("-switch", "Follow the branches that emanate at period doublings and branch points", "",
                             c->do_switch, &c->do_switch, NULL));
  {
    char     *files[CONT_MAX_BRANCH];
    PetscInt  nf = CONT_MAX_BRANCH;
    PetscBool set;
    PetscCall(OFOptionsStringArray("-known",
                                   "Branch files of earlier runs (a.h5,b.h5,...): a branch that runs along one of "
                                   "theirs stops there",
                                   "", files, &nf, &set));
    c->nknown_files = set ? nf : 0; /* read by ContinuationSetUp */
    for (PetscInt f = 0; f < c->nknown_files; f++) {
      PetscCall(PetscStrncpy(c->known_files[f], files[f], sizeof(c->known_files[f])));
      PetscCall(PetscFree(files[f]));
    }
  }
  PetscCall(OFOptionsInt("-max_branches", "Branches per run including the first (1..8)", "", c->max_branches,
                         &c->max_branches, NULL));
  if (c->switch_ds < 0) c->switch_ds = c->ds0; /* the default, shown by -help */
  PetscCall(OFOptionsReal("-switch_ds",
                          "First step off a branch point or period doubling along the new branch (weighted "
                          "arclength, > 0; default -cont_ds), halved on failure",
                          "", c->switch_ds, &c->switch_ds, NULL));
  PetscCall(PetscOptionsBool("-monitor", "One line per point", "", c->monitor, &c->monitor, NULL));
  PetscOptionsEnd();
  PetscCheck(c->ds0 > 0 && c->ds_min > 0 && c->ds_max >= c->ds_min, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-cont_ds %g -cont_ds_min %g -cont_ds_max %g: need 0 < ds_min <= ds_max and ds > 0", (double)c->ds0,
             (double)c->ds_min, (double)c->ds_max);
  PetscCheck(c->switch_ds > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-cont_switch_ds %g: must be > 0",
             (double)c->switch_ds);
  PetscCheck(c->mu_min > 0 && c->mu_max > c->mu_min, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-cont_mu_min %g -cont_mu_max %g: need 0 < mu_min < mu_max", (double)c->mu_min, (double)c->mu_max);
  PetscCheck(c->max_steps >= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-cont_max_steps %" PetscInt_FMT ": must be >= 1", c->max_steps);
  PetscCheck(c->dir == 1 || c->dir == -1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-cont_direction %" PetscInt_FMT ": must be 1 or -1", c->dir);
  PetscCheck(c->rtol > 0 && c->atol > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-cont_rtol %g -cont_atol %g: must be > 0", (double)c->rtol, (double)c->atol);
  PetscCheck(c->max_newton >= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-cont_max_newton %" PetscInt_FMT ": must be >= 1", c->max_newton);
  PetscCheck(c->fd_h > 0 && c->fd_h <= 0.01, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-cont_fd_h %g: must be in (0, 0.01]", (double)c->fd_h);
  PetscCheck(c->min_cos > 0 && c->min_cos < 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-cont_min_cos %g: must be in (0, 1)", (double)c->min_cos);
  PetscCheck(c->max_corr > 0 && c->max_corr <= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-cont_max_correction %g: must be in (0, 1]", (double)c->max_corr);
  PetscCheck(c->loc_tol > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-cont_locate_tol %g: must be > 0",
             (double)c->loc_tol);
  PetscCheck(c->max_branches >= 1 && c->max_branches <= CONT_MAX_BRANCH, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-cont_max_branches %" PetscInt_FMT ": must be in [1, %d]", c->max_branches, CONT_MAX_BRANCH);
  PetscCheck(!c->do_switch || c->stab_on, PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
             "-cont_switch needs the multipliers: drop -cont_stab 0");

  PetscCall(NewtonSetTolerances(c->newton, c->rtol, c->atol));
  PetscCall(NewtonSetMaxIterations(c->newton, c->max_newton));
  PetscCall(NewtonSetFromOptions(c->newton));
  PetscFunctionReturn(0);
}

/* The corrector's arrays and Newton, the first branch's stability solver and the -cont_known files */
PetscErrorCode ContinuationSetUp(Continuation c)
{
  PetscFunctionBeginUser;
  PetscCheck(c->m > 0, PETSC_COMM_SELF, PETSC_ERR_ORDER, "call ContinuationSetFromOptions() first");
  PetscCheck(!c->Y, PETSC_COMM_SELF, PETSC_ERR_ORDER, "ContinuationSetUp() called twice");
  PetscCall(ContCorrectorSetUp(c));
  PetscCall(ContBranchSetUp(c, &c->br[0]));
  PetscCall(ContReadKnown(c));
  PetscFunctionReturn(0);
}

PetscErrorCode ContPushStart(Continuation c, PetscInt branch, PetscInt parent, const PetscReal y[], const PetscReal t[],
                             PetscReal ds, PetscInt dir, ContinuationPointType from, Start **st)
{
  Start *s;

  PetscFunctionBeginUser;
  PetscCheck(c->nstarts < CONT_MAX_BRANCH, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "more than %d branch starts",
             CONT_MAX_BRANCH);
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
  PetscCheck(c->Y, PETSC_COMM_SELF, PETSC_ERR_ORDER, "call ContinuationSetUp() first");
  PetscCheck(mu > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "start mu %g must be > 0", (double)mu);
  PetscCall(PetscArraycpy(c->tmp, x, c->m));
  c->tmp[c->m] = PetscLogReal(mu);
  PetscCall(ContPushStart(c, 0, -1, c->tmp, NULL, c->ds0, c->dir, CONT_POINT_START, NULL));
  PetscFunctionReturn(0);
}

/* The first point of a branch that starts at a point (not a switch): a restart carries its point, a fresh start is
   evaluated; the tangent t is the restart's or computed with border e_lambda, oriented by st->dir. b: work. */
static PetscErrorCode StartAtPoint(Continuation c, Start *st, const PetscReal y[], PetscReal t[], PetscReal b[],
                                   PetscReal ds, ContinuationPoint *p0)
{
  const PetscInt m = c->m;
  PetscBool      ok;
  PetscScalar   *a;

  PetscFunctionBeginUser;
  PetscCall(PetscArraycpy(t, st->t ? st->t : y, m + 1));
  if (!st->t) {
    PetscCall(PetscArrayzero(b, m + 1));
    b[m] = 1;
    PetscCall(ContTangent(c, y, b, t, &ok));
    PetscCheck(ok, PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED,
               "continuation: no tangent at the start (mu = %g): the bordered Jacobian is singular there (a fold in "
               "mu?); start at another mu",
               (double)PetscExpReal(y[m]));
  }
  /* a restart's tangent is the file's: -1 (-cont_reverse) goes back along it */
  for (PetscInt k = 0; k <= m; k++) t[k] *= st->dir;
  if (st->pt.period > 0 && (st->pt.nmult > 0 || !c->stab_on)) { /* a restart with what it needs */
    *p0 = st->pt;
    if (PetscIsNanReal(p0->turn)) PetscCall(ContMeasureTurn(c, y, &p0->turn)); /* a file from before the turn column */
  } else if (st->pt.period > 0) { /* a restart from a run without multipliers: compute them */
    PetscCall(ContEvaluate(c, y, p0));
    p0->residual = st->pt.residual;
    p0->newton   = st->pt.newton;
    p0->turn     = st->pt.turn; /* ContEvaluate() reads the turn of a corrector that did not run */
    if (PetscIsNanReal(p0->turn)) PetscCall(ContMeasureTurn(c, y, &p0->turn));
  } else {
    PetscCall(PetscArraycpy(c->ypred, y, m + 1));
    PetscCall(VecGetArrayWrite(c->Y, &a));
    PetscCall(PetscArraycpy(a, y, m + 1));
    PetscCall(VecRestoreArrayWrite(c->Y, &a));
    Newton      newton;
    PetscInt    nfail0, nfail;
    const char *failure;
    PetscCall(ContGetNewton(c, &newton));
    PetscCall(NewtonGetTrialFailures(newton, &nfail0, NULL));
    PetscCall(NewtonComputeFunction(newton, c->Y, c->G)); /* the start's residual */
    PetscCall(NewtonGetTrialFailures(newton, &nfail, &failure));
    PetscCheck(nfail == nfail0, PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED,
               "continuation: the map cannot be evaluated at the start (mu = %g): %s", (double)PetscExpReal(y[m]),
               failure);
    PetscCall(ContEvaluate(c, y, p0));
    p0->newton = 0;
  }
  p0->type = CONT_POINT_START;
  p0->ds   = ds;
  PetscCall(ContAppendPoint(c, p0, y, t, NULL));
  PetscFunctionReturn(0);
}

/* Predict from (y, t) a step *ds along the tangent (arclength) or in lambda (natural), correct, and check the turn of
   the new tangent and (period-2p branches) that the point is not the period-p orbit; the step is halved on each
   refusal. On success yn, tn hold the point and its tangent and *ds the step that converged; *ok false: the step fell
   below -cont_ds_min. d, b: the predictor direction and border of the last try. */
static PetscErrorCode PredictCorrect(Continuation c, const PetscReal y[], const PetscReal t[], PetscReal *ds,
                                     PetscReal yn[], PetscReal tn[], PetscReal d[], PetscReal b[], PetscInt *its,
                                     PetscBool *ok)
{
  const PetscInt m    = c->m;
  const PetscInt half = c->br[c->cur].half;

  PetscFunctionBeginUser;
  for (;;) {
    PetscReal cosang = 1, defect;
    if (c->type == CONT_ARCLENGTH) {
      PetscCall(PetscArraycpy(d, t, m + 1));
      PetscCall(PetscArraycpy(b, t, m + 1));
    } else {
      PetscCheck(PetscAbsReal(t[m]) > 1e-3, PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED,
                 "continuation: the branch turns (a fold) at mu = %g: natural-parameter continuation cannot pass it; "
                 "use -cont_type arclength",
                 (double)PetscExpReal(y[m]));
      for (PetscInt k = 0; k <= m; k++) d[k] = t[k] / PetscAbsReal(t[m]);
      PetscCall(PetscArrayzero(b, m + 1));
      b[m] = 1;
    }
    PetscCall(ContCorrect(c, y, d, *ds, b, c->max_corr, yn, its, ok));
    if (*ok) {
      PetscCall(ContTangent(c, yn, t, tn, ok));
      if (!*ok && c->type == CONT_ARCLENGTH) {
        /* the corrected point stands; only its tangent solve failed (GMRES broke down on the N = 64 period-2 branch
           past its fold, true residual 0.24, at every step): the secant from the last point is the tangent then, a
           first-order approximation that serves as predictor and border alike */
        PetscReal nrm;
        for (PetscInt k = 0; k <= m; k++) tn[k] = yn[k] - y[k];
        nrm = PetscSqrtReal(WDot(c, tn, tn));
        if (WDot(c, tn, t) < 0) nrm = -nrm;
        for (PetscInt k = 0; k <= m && nrm != 0; k++) tn[k] /= nrm;
        *ok = (PetscBool)(nrm != 0);
        if (*ok && c->monitor)
          PetscCall(PetscPrintf(PETSC_COMM_SELF,
                                "  cont: the tangent solve at mu = %.6e failed; the secant from the last point is its "
                                "tangent\n",
                                (double)PetscExpReal(yn[m])));
      }
      if (!*ok) PetscCall(PetscStrcpy(c->refusal, "the tangent solve failed"));
    }
    if (*ok) {
      cosang = WDot(c, tn, t);
      if (c->type == CONT_NATURAL) cosang = 1;
      *ok = (PetscBool)(cosang >= c->min_cos);
      if (!*ok)
        PetscCall(PetscSNPrintf(c->refusal, sizeof(c->refusal), "tangent turned too fast: cos %.3f < -cont_min_cos %g",
                                (double)cosang, (double)c->min_cos));
    }
    if (*ok && half >= 0) { /* a period-2p branch must not fall back onto the period-p orbit (a solution too) */
      PetscCall(ContFixedPointDefect(c, half, yn, &defect));
      *ok = (PetscBool)(defect > 100 * c->rtol);
      if (!*ok) {
        PetscCall(PetscSNPrintf(c->refusal, sizeof(c->refusal), "landed on the period-%" PetscInt_FMT " orbit",
                                c->br[half].p));
        PetscCall(PetscPrintf(PETSC_COMM_SELF,
                              "  cont: step %.3e from mu = %.6e lands on a period-%" PetscInt_FMT
                              " orbit (|F^%" PetscInt_FMT "(x) - x| = %.2e |x|); halved\n",
                              (double)*ds, (double)PetscExpReal(y[m]), c->br[half].p, c->br[half].p, (double)defect));
      }
    }
    if (*ok) break;
    if (c->monitor)
      PetscCall(PetscPrintf(PETSC_COMM_SELF,
                            "  cont: step %.3e from mu = %.6e refused (corrector %" PetscInt_FMT " its, %s); halved\n",
                            (double)*ds, (double)PetscExpReal(y[m]), *its, c->refusal));
    *ds *= 0.5;
    if (*ds < c->ds_min) break;
  }
  PetscFunctionReturn(0);
}

/* One continuation step from point p0 at (y, t): PredictCorrect, then the multipliers at the new point p1. A step
   across more than one change of stability is halved too, so that each special point has a bracket of its own (on the
   N = 64 straight branch one step of 0.2 took a complex pair out and another one into two reals: the counts alone
   could not tell); at most 4 such halvings a step (each costs a stability solve). */
static PetscErrorCode TakeStep(Continuation c, const PetscReal y[], const PetscReal t[], const ContinuationPoint *p0,
                               PetscReal *ds, PetscReal yn[], PetscReal tn[], PetscReal d[], PetscReal b[],
                               ContinuationPoint *p1, PetscInt *its, PetscBool *ok)
{
  PetscFunctionBeginUser;
  for (PetscInt refine = 0;; refine++) {
    PetscCall(PredictCorrect(c, y, t, ds, yn, tn, d, b, its, ok));
    if (!*ok) break;
    PetscCall(ContEvaluate(c, yn, p1));
    p1->newton = *its;
    p1->type   = CONT_POINT_REGULAR;
    if (c->stab_on && refine < 4 && 0.5 * *ds >= c->ds_min) {
      PetscBool one;
      PetscCall(ContinuationStepResolved(p0, p1, &one));
      if (!one) {
        if (c->monitor)
          PetscCall(PetscPrintf(PETSC_COMM_SELF,
                                "  cont: step %.3e from mu = %.6e refused (the multipliers outside the circle changed "
                                "by more than one event: %" PetscInt_FMT " -> %" PetscInt_FMT " unstable); halved\n",
                                (double)*ds, (double)PetscExpReal(y[c->m]), p0->unstable, p1->unstable));
        *ds *= 0.5;
        continue;
      }
    }
    break;
  }
  PetscFunctionReturn(0);
}

/* A switched branch that reaches one computed already, or any that reaches a -cont_known one, ends at p1 (point yn,
   tangent tn). */
static PetscErrorCode StopIfJoined(Continuation c, const Start *st, const PetscReal yn[], const PetscReal tn[],
                                   ContinuationPoint *p1)
{
  PetscInt seg, file;

  PetscFunctionBeginUser;
  PetscCall(ContJoinsBranch(c, yn, tn, p1->period, p1->legs, st->from != CONT_POINT_START, &seg, &file));
  if (seg < 0) PetscFunctionReturn(0);
  p1->type = CONT_POINT_END;
  if (file < 0)
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "  cont: branch %" PetscInt_FMT " joins branch %" PetscInt_FMT
                          " between its points %" PetscInt_FMT " and %" PetscInt_FMT
                          " at mu = %.6e: stopped (computed already)\n",
                          c->label, c->pts[seg].branch, seg, seg + 1, (double)p1->mu));
  else {
    PetscInt first = seg;
    while (first > 0 && c->known_pts[5 * (first - 1)] == file) first--; /* point numbers within the file */
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "  cont: branch %" PetscInt_FMT " joins branch %d of %s between its points %" PetscInt_FMT
                          " and %" PetscInt_FMT " at mu = %.6e: stopped (computed already)\n",
                          c->label, (int)c->known_pts[5 * seg + 1], c->known_files[file], seg - first, seg - first + 1,
                          (double)p1->mu));
  }
  PetscFunctionReturn(0);
}

/* One branch from its start: the first point (StartAtPoint, or ContSwitchFirstStep off a branch point or period
   doubling), then up to -cont_max_steps steps, each with the special points it crossed located and appended before
   its own point. */
static PetscErrorCode BranchSteps(Continuation c, Start *st, PetscReal y[], PetscReal t[], PetscReal yn[],
                                  PetscReal tn[], PetscReal d[], PetscReal b[])
{
  const PetscInt    m  = c->m;
  PetscReal         ds = st->ds;
  ContinuationPoint p0 = {0}, p1 = {0};
  PetscInt          its;
  PetscBool         ok;

  PetscFunctionBeginUser;
  PetscCall(PetscArraycpy(y, st->y, m + 1));
  c->lin_valid = PETSC_FALSE;
  if (st->pt.nmult > 0 || st->from == CONT_POINT_START) PetscCall(StartAtPoint(c, st, y, t, b, ds, &p0));
  else {
    PetscCall(ContSwitchFirstStep(c, st, y, t, yn, d, b, &ds, &p0, &ok));
    if (!ok) PetscFunctionReturn(0);
  }
  for (PetscInt step = 0; step < c->max_steps; step++) {
    PetscCall(TakeStep(c, y, t, &p0, &ds, yn, tn, d, b, &p1, &its, &ok));
    if (!ok) { /* the branch ends here with a diagnosis; the points so far are in the file */
      c->nlost++;
      PetscCall(PetscPrintf(PETSC_COMM_SELF,
                            "continuation: branch %" PetscInt_FMT " LOST at mu = %g: the step fell below "
                            "-cont_ds_min %g (the last refusal: %s); lower -cont_ds_min, tighten -integ_ts_rtol or "
                            "restart from the last point with another -cont_ds\n",
                            c->cur, (double)PetscExpReal(y[m]), (double)c->ds_min, c->refusal));
      break;
    }
    { /* special points between p0 and p1 */
      PetscBool fold = (PetscBool)(c->type == CONT_ARCLENGTH && t[m] * tn[m] < 0), has[CONT_POINT_NS + 1];
      PetscCall(ContinuationCrossings(c->stab_on ? &p0 : NULL, c->stab_on ? &p1 : NULL, fold, has));
      for (PetscInt k = CONT_POINT_FOLD; k <= CONT_POINT_NS; k++)
        if (has[k]) PetscCall(ContLocate(c, (ContinuationPointType)k, y, t, &p0, ds, &p1, tn, d, b));
    }
    /* step size for the next step: grow on easy corrections, shrink on hard ones */
    if (its <= 2) ds = PetscMin(1.5 * ds, c->ds_max);
    else if (its >= 5) ds = PetscMax(0.6 * ds, c->ds_min);
    p1.ds = ds;
    if (p1.mu <= c->mu_min || p1.mu >= c->mu_max || step == c->max_steps - 1) p1.type = CONT_POINT_END;
    if (step > 0 && (st->from != CONT_POINT_START || c->nknown)) PetscCall(StopIfJoined(c, st, yn, tn, &p1));
    PetscCall(ContAppendPoint(c, &p1, yn, tn, NULL));
    PetscCall(PetscArraycpy(y, yn, m + 1));
    PetscCall(PetscArraycpy(t, tn, m + 1));
    p0 = p1;
    if (p1.type == CONT_POINT_END) break;
  }
  PetscFunctionReturn(0);
}

/* The work space of BranchSteps is freed here also after an error: a signal stops the run inside a step
   (PETSC_ERR_SIG), and the program ends with -malloc_dump listing nothing. */
static PetscErrorCode RunBranch(Continuation c, Start *st)
{
  const PetscInt m = c->m;
  PetscReal     *y, *t, *yn, *tn, *d, *b;
  PetscErrorCode ierr;

  PetscFunctionBeginUser;
  c->cur   = st->branch;
  c->label = c->nlabels++;
  /* a refinement (RefineProducts) holds for the branch it was made on */
  PetscCall(StrobeResetDerivativeStep(CurStrobe(c)));
  PetscCall(PetscMalloc6(m + 1, &y, m + 1, &t, m + 1, &yn, m + 1, &tn, m + 1, &d, m + 1, &b));
  ierr = BranchSteps(c, st, y, t, yn, tn, d, b);
  PetscCall(PetscFree6(y, t, yn, tn, d, b));
  PetscCall(ierr); /* reported already */
  PetscFunctionReturn(0);
}

PetscErrorCode ContinuationRun(Continuation c)
{
  PetscFunctionBeginUser;
  PetscCheck(c->nstarts > 0, PETSC_COMM_SELF, PETSC_ERR_ORDER,
             "ContinuationRun(): no start (ContinuationSetStart or -cont_restart)");
  while (c->nrun < c->nstarts) {
    Start *st = &c->starts[c->nrun++];
    if (st->from == CONT_POINT_PD) PetscCall(ContAddDoubledBranch(c, st));
    if (st->from != CONT_POINT_START)
      PetscCall(PetscPrintf(PETSC_COMM_SELF,
                            "  cont: branch %" PetscInt_FMT " (period %" PetscInt_FMT
                            ") from the %s of point %" PetscInt_FMT "\n",
                            c->nlabels, c->br[st->branch].p, ContinuationPointTypes[st->from], st->parent));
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
  const PetscReal h = 1e-6, *x = c->pts_x + i * m, *w = c->pts_vector + i * m;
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
  /* a straight orbit is symmetric; its map-error kappa has no parity */
  if (c->pts[i].kappa_rms < CONT_STRAIGHT_KAPPA) ks = 0;
  if (ks > 1e-3)
    PetscCall(PetscViewerASCIIPrintf(v, "    symmetry: the orbit is not point-symmetric (|k(s) + k(1-s)|/|k| = %.1e)\n",
                                     (double)ks));
  else if (vs <= 1e-3)
    PetscCall(PetscViewerASCIIPrintf(v,
                                     "    symmetry: the critical vector keeps the orbit's point symmetry (defects "
                                     "%.1e, %.1e)\n",
                                     (double)ks, (double)vs));
  else if (va <= 1e-3)
    PetscCall(PetscViewerASCIIPrintf(v,
                                     "    symmetry: the critical vector breaks the orbit's point symmetry (defects "
                                     "%.1e, %.1e): a symmetry-breaking bifurcation, mirror-image branches\n",
                                     (double)ks, (double)va));
  else
    PetscCall(PetscViewerASCIIPrintf(v, "    symmetry: the critical vector has no definite parity (%.1e, %.1e)\n",
                                     (double)vs, (double)va));
  PetscCall(PetscFree5(xs, R, k, kp, km));
  PetscFunctionReturn(0);
}

PetscErrorCode ContinuationView(Continuation c, PetscViewer v)
{
  PetscInt    nspecial = 0;
  StrobeSpace space;

  PetscFunctionBeginUser;
  PetscCall(StrobeGetSpace(c->br[0].strobe, &space));
  PetscCall(PetscViewerASCIIPrintf(v,
                                   "Continuation (%s in log mu, %" PetscInt_FMT " branch(es), %" PetscInt_FMT
                                   " points):\n",
                                   ContinuationTypes[c->type], c->nlabels, c->npts));
  for (PetscInt i = 0; i < c->npts; i++) {
    const ContinuationPoint *p = &c->pts[i];
    if (p->type < CONT_POINT_FOLD) continue;
    nspecial++;
    PetscCall(PetscViewerASCIIPrintf(v,
                                     "  %-16s branch %" PetscInt_FMT " (period %" PetscInt_FMT
                                     ")  mu = %.6e  kappa rms %.4e  test function %.2e\n",
                                     ContinuationPointTypes[p->type], p->branch, p->period, (double)p->mu,
                                     (double)p->kappa_rms, (double)p->test));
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
    if (first >= 0)
      PetscCall(PetscViewerASCIIPrintf(v,
                                       "  branch %" PetscInt_FMT " (period %" PetscInt_FMT
                                       "): mu %.4e .. %.4e, %" PetscInt_FMT " stable and %" PetscInt_FMT
                                       " unstable points\n",
                                       b, c->pts[first].period, (double)c->pts[first].mu, (double)c->pts[last].mu, nst,
                                       nun));
    if (first >= 0 && kmax < CONT_STRAIGHT_KAPPA) { /* the rod's orientation (mod 180 degrees) at its first point */
      PetscInt   N, dim;
      PetscReal *R, angle;
      PetscCall(FilamentGetBeads(c->fil, &N, &dim));
      PetscCall(PetscMalloc1(N * dim, &R));
      PetscCall(StrobeToPositions(c->br[0].strobe, c->pts_x + first * c->m, R));
      PetscCall(FilamentOrientation(c->fil, R, &angle));
      angle *= 180 / PETSC_PI;
      angle -= 180 * PetscFloorReal(angle / 180);
      PetscCall(PetscFree(R));
      PetscCall(PetscViewerASCIIPrintf(
          v,
          "    note: a straight branch, the rod at %.4g degrees from x; straight rods at "
          "every orientation are orbits too, and they lose stability at other mu (docs/limits.md; "
          "bench/straight_angles.sh)\n",
          (double)angle));
    }
    if (first >= 0 && space == STROBE_SPACE_CURVATURE && turn > STAB_TURN_TOL)
      PetscCall(PetscViewerASCIIPrintf(v,
                                       "    WARNING: its orbits turn by up to %.1e rad a map: they are fixed points of "
                                       "the curvature map, which resets the orientation every map, not periodic orbits "
                                       "of the filament, and their stability is the reset map's (src/stability.c); "
                                       "-orbit_space shape gives the filament's\n",
                                       (double)turn));
  }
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
  PetscCall(NewtonDestroy(&c->newton));
  PetscCall(VecDestroy(&c->Y));
  PetscCall(VecDestroy(&c->G));
  PetscCall(VecDestroy(&c->Z));
  PetscCall(VecDestroy(&c->E));
  PetscCall(VecDestroy(&c->Xm));
  PetscCall(PetscFree6(c->ypred, c->border, c->dfdlambda, c->ylin, c->tmp, c->tmp2));
  PetscCall(PetscFree4(c->pts, c->pts_x, c->pts_tangent, c->pts_vector));
  PetscCall(PetscFree(c->known_pts));
  PetscCall(PetscFree(c->known_x));
  PetscCall(PetscFree(c));
  *cont = NULL;
  PetscFunctionReturn(0);
}

/* For the programs' handling of SIGINT/SIGTERM (orbitcont_main.c): the corrector's SNES, whose KSP also serves the
   tangent solves, and the number of points written to the output so far. */
PetscErrorCode ContinuationGetSNES(Continuation c, SNES *snes)
{
  PetscFunctionBeginUser;
  PetscCall(NewtonGetSNES(c->newton, snes));
  PetscFunctionReturn(0);
}

PetscErrorCode ContinuationGetPointCount(Continuation c, PetscInt *n)
{
  PetscFunctionBeginUser;
  *n = c->npts;
  PetscFunctionReturn(0);
}

/* Phase: dynamical-phase classification of a stroboscopic run (paper Sec. III A and App. "Detailed description of
   the dynamical phases"). The paper classifies by eye from the intrinsic (curvature) stroboscopic snapshots; here the
   same reading is made quantitative with |kappa|_2 = (int kappa^2 ds)^(1/2) and relative return errors over a late
   window of the run. Decision (defaults in brackets; the reasons in PhaseSetFromOptions and docs/options.md):
     straight           max |kappa| at phase 0 over the window < straight_tol [0.1 / L]
     period p           smallest p <= max_period [4] with phase-0 return error |k(t)-k(t-pT)|/s(t) <= repeat_tol [2e-2],
                        s(t) = the largest |kappa| of the period ending at t (its m + 1 snapshots), so that nearly
   straight period ends of a strongly buckled period are not judged on their own small norm (Fig. 2 E) complex ... but
   the in-between phases do not repeat (error > between_tol [0.1]): Fig. 2 D complex transient... p = 1 and >= transient
   [10] periods of the run changed shape by > shape_tol [0.1]: Fig. 2 E periodic buckling / two-period / multi-period
   otherwise (p = 1 / 2 / > 2): Fig. 2 A, B no period          complex if the shape changed by > shape_tol in a period
   of the window or in >= transient periods of the run (Fig. 2 C), else unsettled (a simple shape still growing or
   decaying) */
#include <phase.h>
#include <private/options.h>

const char *const PhaseTypes[] = {
    "straight", "periodic_buckling", "two_period", "complex", "complex_transient", "multi_period", "unsettled",
    "failed",   "PhaseType",         "PHASE_",     NULL};

struct _p_Phase {
  MPI_Comm  comm;
  PetscReal straight_tol, repeat_tol, between_tol, shape_tol, swim_tol;
  PetscInt  transient, max_period, window;
};

PetscErrorCode PhaseCreate(MPI_Comm comm, Phase *phase)
{
  Phase ph;

  PetscFunctionBeginUser;
  PetscCall(PetscCalloc1(1, &ph));
  ph->comm         = comm;
  ph->straight_tol = 0.1;
  ph->repeat_tol   = 2e-2;
  ph->between_tol  = 0.1;
  ph->shape_tol    = 0.1;
  ph->swim_tol     = 1e-6;
  ph->transient    = 10;
  ph->max_period   = 4;
  ph->window       = 0;
  *phase           = ph;
  PetscFunctionReturn(0);
}

static PetscErrorCode PhaseCheck(Phase ph)
{
  PetscFunctionBeginUser;
  PetscCheck(ph->straight_tol > 0 && PetscIsNormalReal(ph->straight_tol), ph->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-phase_straight_tol %g: must be a finite number > 0", (double)ph->straight_tol);
  PetscCheck(ph->repeat_tol > 0 && ph->repeat_tol < 1, ph->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-phase_repeat_tol %g: must be in (0, 1)", (double)ph->repeat_tol);
  PetscCheck(ph->between_tol >= ph->repeat_tol && PetscIsNormalReal(ph->between_tol), ph->comm,
             PETSC_ERR_ARG_OUTOFRANGE, "-phase_between_tol %g: must be finite and >= -phase_repeat_tol (%g)",
             (double)ph->between_tol, (double)ph->repeat_tol);
  PetscCheck(ph->shape_tol > 0 && ph->shape_tol < 2, ph->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-phase_shape_tol %g: must be in (0, 2)", (double)ph->shape_tol);
  PetscCheck(ph->swim_tol > 0 && PetscIsNormalReal(ph->swim_tol), ph->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-phase_swim_tol %g: must be a finite number > 0", (double)ph->swim_tol);
  PetscCheck(ph->transient >= 1, ph->comm, PETSC_ERR_ARG_OUTOFRANGE, "-phase_transient %" PetscInt_FMT ": must be >= 1",
             ph->transient);
  PetscCheck(ph->max_period >= 1 && ph->max_period <= PHASE_MAX_PERIOD_LIMIT, ph->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-phase_max_period %" PetscInt_FMT ": must be in [1, %d]", ph->max_period, PHASE_MAX_PERIOD_LIMIT);
  PetscCheck(ph->window >= 0, ph->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-phase_window %" PetscInt_FMT ": must be >= 0 (0: automatic)", ph->window);
  PetscFunctionReturn(0);
}

PetscErrorCode PhaseSetFromOptions(Phase ph)
{
  PetscFunctionBeginUser;
  PetscOptionsBegin(ph->comm, "phase_", "Dynamical-phase classification (stroboscopic curvature)", "Phase");
  /* 0.1/L: 3.6 x |kappa| of the default start (1e-3 sin(2 pi s): 0.028); a buckled state has O(1..30). As a mode-2
     deflection w = A sin(2 pi s), |kappa|_2 = 27.9 A, so 0.1 means a deflection of 0.4 % of L. */
  PetscCall(OFOptionsReal("-straight_tol", "Straight if |kappa|_2 < this (units 1/L) at every period end of the window",
                          "PhaseSetTolerances", ph->straight_tol, &ph->straight_tol, NULL));
  /* 2e-2: twice the paper's own test for an orbit of the map (|N_p(kappa)|/|kappa| <= 0.01), because an evolved state
     that rotates slowly cannot repeat exactly in curvature (the shear is not rotation-invariant) and the paper counts
     such states (two-period "rotated after two cycles"): Fig. 2 B at N = 256 turns by ~0.01 rad per period and keeps a
     lag-2 error of 0.6-0.9e-2; a linear mode growing 7 % per period (N = 32, mu = 2e5) has 7.8e-2 */
  PetscCall(OFOptionsReal("-repeat_tol",
                          "Period p if |kappa(t) - kappa(t - pT)|_2 / (largest |kappa|_2 of the period ending at t) <= "
                          "this at every period end of the window, in (0, 1)",
                          "PhaseSetTolerances", ph->repeat_tol, &ph->repeat_tol, NULL));
  /* 0.1: Fig. 2 D, a visible difference of the shapes between the period ends; a slow rotation (N = 32) gives 2e-2 */
  PetscCall(OFOptionsReal(
      "-between_tol",
      "A stroboscopically periodic state is complex if the return error at the in-between snapshots exceeds this",
      "PhaseSetTolerances", ph->between_tol, &ph->between_tol, NULL));
  PetscCall(OFOptionsReal("-shape_tol",
                          "A period is complex if the normalised shape kappa/|kappa| moved by more than this from each "
                          "of the last max_period ones (either sign), in (0, 2)",
                          "PhaseSetTolerances", ph->shape_tol, &ph->shape_tol, NULL));
  PetscCall(OFOptionsReal(
      "-swim_tol",
      "Swimming if the centroid moves more than this (units of L) or bond 0 turns more than this (radians) per period",
      "PhaseSetTolerances", ph->swim_tol, &ph->swim_tol, NULL));
  /* 10 periods: a buckling transient (growth and saturation of one mode) changes the shape for a few periods only */
  PetscCall(OFOptionsInt("-transient",
                         "Complex transient: a period-1 state after at least this many complex periods (also: complex "
                         "if nothing repeats after as many)",
                         "PhaseSetTransient", ph->transient, &ph->transient, NULL));
  /* 4: the paper finds period-2 and period-4 orbits (Sec. III C); a period-3 cycle appears at N = 32, mu = 4.2e5 */
  PetscCall(OFOptionsInt("-max_period", "Largest period looked for (1..8); periods > 2 are reported as multi_period",
                         "PhaseSetMaxPeriod", ph->max_period, &ph->max_period, NULL));
  PetscCall(OFOptionsInt("-window", "Late window, periods (0: max(4, periods/4))", "PhaseSetWindow", ph->window,
                         &ph->window, NULL));
  PetscOptionsEnd();
  PetscCall(PhaseCheck(ph));
  PetscFunctionReturn(0);
}

PetscErrorCode PhaseSetTolerances(Phase ph, PetscReal straight, PetscReal repeat, PetscReal between, PetscReal shape,
                                  PetscReal swim)
{
  PetscFunctionBeginUser;
  ph->straight_tol = straight;
  ph->repeat_tol   = repeat;
  ph->between_tol  = between;
  ph->shape_tol    = shape;
  ph->swim_tol     = swim;
  PetscCall(PhaseCheck(ph));
  PetscFunctionReturn(0);
}

PetscErrorCode PhaseGetTolerances(Phase ph, PetscReal *straight, PetscReal *repeat, PetscReal *between,
                                  PetscReal *shape, PetscReal *swim)
{
  PetscFunctionBeginUser;
  if (straight) *straight = ph->straight_tol;
  if (repeat) *repeat = ph->repeat_tol;
  if (between) *between = ph->between_tol;
  if (shape) *shape = ph->shape_tol;
  if (swim) *swim = ph->swim_tol;
  PetscFunctionReturn(0);
}

PetscErrorCode PhaseSetTransient(Phase ph, PetscInt periods)
{
  PetscFunctionBeginUser;
  ph->transient = periods;
  PetscCall(PhaseCheck(ph));
  PetscFunctionReturn(0);
}

PetscErrorCode PhaseSetMaxPeriod(Phase ph, PetscInt p)
{
  PetscFunctionBeginUser;
  ph->max_period = p;
  PetscCall(PhaseCheck(ph));
  PetscFunctionReturn(0);
}

PetscErrorCode PhaseSetWindow(Phase ph, PetscInt periods)
{
  PetscFunctionBeginUser;
  ph->window = periods;
  PetscCall(PhaseCheck(ph));
  PetscFunctionReturn(0);
}

PetscErrorCode PhaseDestroy(Phase *phase)
{
  PetscFunctionBeginUser;
  PetscCall(PetscFree(*phase));
  PetscFunctionReturn(0);
}

PetscErrorCode PhaseView(Phase ph, PetscViewer v)
{
  PetscFunctionBeginUser;
  PetscCall(PetscViewerASCIIPrintf(
      v,
      "Phase classifier: straight |kappa| < %g/L, repeat %g, between %g, shape %g, transient %" PetscInt_FMT
      " periods, max period %" PetscInt_FMT ", window %" PetscInt_FMT "%s, swim %g\n",
      (double)ph->straight_tol, (double)ph->repeat_tol, (double)ph->between_tol, (double)ph->shape_tol, ph->transient,
      ph->max_period, ph->window, ph->window ? "" : " (auto)", (double)ph->swim_tol));
  PetscFunctionReturn(0);
}

/* (int f^2 ds)^(1/2) with ds = a = 1/(ncurv + 1) */
static PetscReal Norm(PetscInt nc, const PetscReal x[])
{
  PetscReal s = 0;
  for (PetscInt i = 0; i < nc; i++) s += x[i] * x[i];
  return PetscSqrtReal(s / (nc + 1));
}

static PetscReal DiffNorm(PetscInt nc, const PetscReal x[], PetscReal sgn, const PetscReal y[])
{
  PetscReal s = 0;
  for (PetscInt i = 0; i < nc; i++) s += (x[i] - sgn * y[i]) * (x[i] - sgn * y[i]);
  return PetscSqrtReal(s / (nc + 1));
}

PetscErrorCode PhaseClassify(Phase ph, PetscInt n, PetscInt m, PetscInt nc, const PetscReal kappa[],
                             const PetscReal cen[], const PetscReal ang[], PhaseResult *r)
{
  const PetscReal floor =
      ph->straight_tol; /* return errors are taken against max(largest |kappa| of the period, straight_tol) */
  const PetscInt  pmax  = PetscMin(ph->max_period, n - 1); /* a short run (a checkpoint) is judged on what it has */
  PetscInt        W, first, q;
  PetscReal      *nrm, *scl;

  PetscFunctionBeginUser;
  PetscCheck(n >= 2, ph->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "phase classification of %" PetscInt_FMT " periods: needs at least 2", n);
  PetscCheck(m >= 1 && nc >= 1, ph->comm, PETSC_ERR_ARG_OUTOFRANGE,
             "phase classification: strobe %" PetscInt_FMT " and curvature length %" PetscInt_FMT " must be >= 1", m,
             nc);
  PetscCall(PetscMemzero(r, sizeof(*r)));
  W = ph->window ? ph->window : PetscMax(4, n / 4);
  W = PetscMin(W, n - pmax); /* every lag up to max_period stays inside the run */
  first      = n - W + 1;                /* window: period ends first..n */
  r->periods = n;
  r->window  = W;
  PetscCall(PetscMalloc2(n * m + 1, &nrm, n + 1, &scl));
  for (PetscInt j = 0; j <= n * m; j++) {
    nrm[j] = Norm(nc, &kappa[j * nc]);
    PetscCheck(!PetscIsInfOrNanReal(nrm[j]), ph->comm, PETSC_ERR_FP,
               "phase classification: curvature at snapshot %" PetscInt_FMT " is not finite", j);
  }
  /* the scale of return errors in period k = 1..n (snapshots (k-1) m .. k m): its largest |kappa|, at least
   * straight_tol */
  for (PetscInt k = 1; k <= n; k++) {
    scl[k] = floor;
    for (PetscInt j = (k - 1) * m; j <= k * m; j++) scl[k] = PetscMax(scl[k], nrm[j]);
  }
  for (PetscInt k = first; k <= n; k++) {
    r->amplitude += nrm[k * m] / W;
    r->amplitude_max = PetscMax(r->amplitude_max, nrm[k * m]);
  }
  for (PetscInt p = 1; p <= pmax; p++) {
    PetscReal e = 0;
    for (PetscInt k = first; k <= n; k++)
      e = PetscMax(e, DiffNorm(nc, &kappa[k * m * nc], 1, &kappa[(k - p) * m * nc]) / scl[k]);
    r->ret[p - 1] = e;
    if (!r->period && e <= ph->repeat_tol) r->period = p;
  }
  for (PetscInt k = first; k <= n; k++)
    r->mirror = PetscMax(r->mirror, DiffNorm(nc, &kappa[k * m * nc], -1, &kappa[(k - 1) * m * nc]) / scl[k]);
  {
    const PetscInt p = r->period ? r->period : 1;
    for (PetscInt j = first * m - (m - 1); j <= n * m; j++)
      r->between =
          PetscMax(r->between, DiffNorm(nc, &kappa[j * nc], 1, &kappa[(j - p * m) * nc]) / scl[(j + m - 1) / m]);
  }
  /* complex periods: the normalised shape moved from each of the last max_period shapes (either sign, so a growing
     or sign-alternating linear mode and a settled p-cycle count as simple); near-straight states are not judged */
  for (PetscInt k = 1; k <= n; k++) {
    PetscReal c = PETSC_MAX_REAL;
    PetscBool judged = PETSC_FALSE;
    if (nrm[k * m] < floor) continue;
    for (PetscInt l = 1; l <= PetscMin(pmax, k); l++) {
      const PetscReal *x = &kappa[k * m * nc], *y = &kappa[(k - l) * m * nc];
      if (nrm[(k - l) * m] < floor) continue;
      judged = PETSC_TRUE;
      for (PetscInt s = -1; s <= 1; s += 2) {
        PetscReal d = 0;
        for (PetscInt i = 0; i < nc; i++) {
          const PetscReal u = x[i] / nrm[k * m] - s * y[i] / nrm[(k - l) * m];
          d += u * u;
        }
        c = PetscMin(c, PetscSqrtReal(d / (nc + 1)));
      }
    }
    if (judged && c > ph->shape_tol) {
      r->complex_periods++;
      if (k >= first) r->complex_window++;
    }
  }
  /* complex transient is the paper's "settles to a fixed spatially complex shape": period 1 after a complex stage; a
     2- or 4-cycle keeps its name whatever came before (complex_periods tells). A state that repeats nothing is complex
     if it changes shape in the window or had a complex stage (still drifting), unsettled if it only grew or decayed. */
  if (r->amplitude_max < ph->straight_tol) r->phase = PHASE_STRAIGHT;
  else if (r->period) {
    if (r->between > ph->between_tol) r->phase = PHASE_COMPLEX;
    else if (r->period == 1)
      r->phase = r->complex_periods >= ph->transient ? PHASE_COMPLEX_TRANSIENT : PHASE_PERIODIC_BUCKLING;
    else r->phase = r->period == 2 ? PHASE_TWO_PERIOD : PHASE_MULTI_PERIOD;
  } else r->phase = r->complex_window > 0 || r->complex_periods >= ph->transient ? PHASE_COMPLEX : PHASE_UNSETTLED;
  /* swimming over q periods, the largest multiple of the period inside the window */
  q = r->period ? r->period * PetscMax(1, W / r->period) : W;
  if (cen && ang) {
    PetscReal d2 = 0;
    for (PetscInt c = 0; c < 3; c++) d2 += PetscSqr(cen[n * m * 3 + c] - cen[(n - q) * m * 3 + c]);
    r->displacement = PetscSqrtReal(d2) / q;
    r->rotation     = (ang[n * m] - ang[(n - q) * m]) / q; /* angle is continuous (unwrapped) along the run */
    r->swimming     = (PetscBool)(r->phase != PHASE_STRAIGHT && r->phase != PHASE_UNSETTLED &&
                              (r->displacement > ph->swim_tol || PetscAbsReal(r->rotation) > ph->swim_tol));
  }
  PetscCall(PetscFree2(nrm, scl));
  PetscFunctionReturn(0);
}

PetscErrorCode PhaseWriteAttributes(Phase ph, IOFile f, const char *g)
{
  PetscFunctionBeginUser;
  PetscCall(IOWriteAttributeReal(f, g, "phase_straight_tol", ph->straight_tol));
  PetscCall(IOWriteAttributeReal(f, g, "phase_repeat_tol", ph->repeat_tol));
  PetscCall(IOWriteAttributeReal(f, g, "phase_between_tol", ph->between_tol));
  PetscCall(IOWriteAttributeReal(f, g, "phase_shape_tol", ph->shape_tol));
  PetscCall(IOWriteAttributeReal(f, g, "phase_swim_tol", ph->swim_tol));
  PetscCall(IOWriteAttributeInt(f, g, "phase_transient", ph->transient));
  PetscCall(IOWriteAttributeInt(f, g, "phase_max_period", ph->max_period));
  PetscCall(IOWriteAttributeInt(f, g, "phase_window", ph->window));
  PetscFunctionReturn(0);
}

PetscErrorCode PhaseResultWrite(const PhaseResult *r, IOFile f, const char *g)
{
  PetscFunctionBeginUser;
  PetscCall(IOWriteAttributeString(f, g, "phase", PhaseTypes[r->phase]));
  PetscCall(IOWriteAttributeInt(f, g, "phase_code", (PetscInt)r->phase));
  PetscCall(IOWriteAttributeInt(f, g, "phase_period", r->period));
  PetscCall(IOWriteAttributeInt(f, g, "phase_window_used", r->window));
  PetscCall(IOWriteAttributeReal(f, g, "amplitude", r->amplitude));
  PetscCall(IOWriteAttributeReal(f, g, "amplitude_max", r->amplitude_max));
  PetscCall(IOWriteAttributeReal(f, g, "return_error_1", r->ret[0]));
  PetscCall(IOWriteAttributeReal(f, g, "return_error_2", r->ret[1]));
  PetscCall(IOWriteAttributeReal(f, g, "between_error", r->between));
  PetscCall(IOWriteAttributeReal(f, g, "mirror_error", r->mirror));
  PetscCall(IOWriteAttributeInt(f, g, "complex_periods", r->complex_periods));
  PetscCall(IOWriteAttributeInt(f, g, "complex_periods_window", r->complex_window));
  PetscCall(IOWriteAttributeReal(f, g, "displacement_per_period", r->displacement));
  PetscCall(IOWriteAttributeReal(f, g, "rotation_per_period", r->rotation));
  PetscCall(IOWriteAttributeInt(f, g, "swimming", (PetscInt)r->swimming));
  PetscFunctionReturn(0);
}

/* Orbit: N_p(x) = F^p(x) - x = 0 by the Newton layer (newton.c: the shell Jacobian D F^p v - v, trial failures,
   convergence |N_p| <= rtol |x| or |N_p| <= atol (the straight orbit x = 0), the products' step refinement), in
   stages of map accuracy. Deflation (Farrell et al.), completed here through the layer's hooks, multiplies the
   residual by prod_i (s_i^2/|x - x_i|^2 + 1), s_i = max(|x_i|, 1), so that Newton is repelled from known orbits. */
#include <orbit.h>
#include <newton.h>
#include <phase.h>
#include <stability.h>
#include <private/options.h>

#define ORBIT_MAX_DEFLATED 256 /* deflated states of an orbit solve (-orbit_deflate files, continuation's switches) */

struct _p_Orbit {
  Strobe     strobe;
  Filament   fil;
  Newton     newton;             /* the Newton-Krylov solver of N_p(x) = 0 (unprefixed SNES options) */
  char      *prefix;             /* of its options (OrbitSetOptionsPrefix; NULL: none) */
  Vec        x;
  PetscInt   m, n, p;
  PetscReal  rtol, atol, guess_amp;
  PetscBool  adapt_tol;          /* solve in stages of increasing map accuracy */
  PetscBool  error_budget;       /* re-evaluate the map at rtol/100 at the solution */
  PetscBool  guess_pending;      /* the -orbit_guess spec is computed by OrbitSolve() unless a guess is set */
  PetscInt   stage;              /* the stage of map accuracy being solved */
  PetscInt   stagnation;         /* -orbit_stagnation k: stop when k Newton iterations reduced the residual < 2x */
  PetscReal *defl;          /* deflated solutions, ndefl x m */
  char      *defl_files[16]; /* -orbit_deflate, read by OrbitSetUp */
  PetscInt   ndefl_files;
  PetscBool  setup;
  PetscReal  dradius2[ORBIT_MAX_DEFLATED]; /* their squared repulsion radii (<= 0: max(|x_i|^2, 1)) */
  PetscInt   ndefl;
  PetscReal *states;        /* (p + 1) x n positions of the solution */
  PetscReal  hist[256];
  PetscInt   hist_its[256];
  OrbitInfo  info;
  char       guess[PETSC_MAX_PATH_LEN + 16];
  char       guess_note[256]; /* how the free evolution of an evolve:<n> guess ended (OrbitGuessPhase) */
  PetscInt   guess_period;    /* its period when that does not divide p (0 otherwise) */
  /* failure diagnosis: a map that could not be evaluated at the best iterate after the solve (at a Newton trial point
     the Newton layer counts it) */
  PetscInt   map_failures;
  char       map_failure[1024];
  PetscBool  states_unevaluated; /* the best iterate's p periods could not be integrated: every state row is x */
};

/* Deflation factor M(x) = prod_i (s_i^2/|x - x_i|^2 + 1), s_i = max(|x_i|, 1): the distance is measured relative
   to the size of the deflated orbit, so the repulsion acts on the scale of the orbit whatever its units; and,
   if g != NULL, the gradient of M. */
static void DeflatedDistance(Orbit o, PetscInt i, const PetscReal x[], PetscReal *d2, PetscReal *n2)
{
  const PetscReal *xi = &o->defl[i * o->m];

  *d2 = *n2 = 0; /* |x - x_i|^2 and |x_i|^2 */
  for (PetscInt k = 0; k < o->m; k++) {
    *d2 += (x[k] - xi[k]) * (x[k] - xi[k]);
    *n2 += xi[k] * xi[k];
  }
}

static PetscErrorCode Deflation(Orbit o, const PetscReal x[], PetscReal *M, PetscReal g[])
{
  PetscFunctionBeginUser;
  *M = 1;
  if (g) PetscCall(PetscArrayzero(g, o->m));
  for (PetscInt i = 0; i < o->ndefl; i++) {
    const PetscReal *xi = &o->defl[i * o->m];
    PetscReal        d2, s2, mi;
    DeflatedDistance(o, i, x, &d2, &s2);
    s2 = o->dradius2[i] > 0 ? o->dradius2[i] : PetscMax(s2, 1);
    mi = s2 / d2 + 1;
    *M *= mi;
    if (g)
      for (PetscInt k = 0; k < o->m; k++) g[k] += -2 * s2 * (x[k] - xi[k]) / (d2 * d2 * mi); /* d log m_i / dx */
  }
  if (g)
    for (PetscInt k = 0; k < o->m; k++) g[k] *= *M;
  PetscFunctionReturn(0);
}

/* The Newton layer's completion of N_p(x) = F^p(x) - x: the deflation factor, which also ranks the iterates (the best
   iterate is judged by the deflated residual, so a failed deflated solve never returns a deflated orbit; absolute,
   as SNES's merit function: a residual relative to |x| would prefer a diverged iterate with huge |x|). */
static PetscErrorCode DeflateResidual(void *ctx, const PetscReal x[], PetscReal f[], PetscReal *merit)
{
  Orbit     o = (Orbit)ctx;
  PetscReal M;

  PetscFunctionBeginUser;
  PetscCall(Deflation(o, x, &M, NULL));
  *merit = M * *merit;
  if (M != 1)
    for (PetscInt k = 0; k < o->m; k++) f[k] *= M;
  PetscFunctionReturn(0);
}

/* J v = M (D F^p v - v) + N (grad M . v), given y = D F^p v - v */
static PetscErrorCode DeflateProduct(void *ctx, const PetscReal v[], PetscReal y[])
{
  Orbit            o = (Orbit)ctx;
  const PetscReal *xlast, *Nlast;
  PetscReal        M, gv = 0, *g;

  PetscFunctionBeginUser;
  if (!o->ndefl) PetscFunctionReturn(0);
  PetscCall(NewtonGetLastEvaluation(o->newton, &xlast, &Nlast, NULL, NULL, NULL));
  PetscCall(PetscMalloc1(o->m, &g));
  PetscCall(Deflation(o, xlast, &M, g));
  for (PetscInt k = 0; k < o->m; k++) gv += g[k] * v[k];
  for (PetscInt k = 0; k < o->m; k++) y[k] = M * y[k] + gv * Nlast[k];
  PetscCall(PetscFree(g));
  PetscFunctionReturn(0);
}

/* Convergence judges the undeflated residual of the current iterate */
static PetscErrorCode UndeflatedNorms(void *ctx, PetscInt it, PetscReal *xnorm, PetscReal *fnorm, PetscBool *test)
{
  Orbit     o = (Orbit)ctx;
  PetscBool valid;
  PetscReal gnorm;

  PetscFunctionBeginUser;
  PetscCall(NewtonGetLastEvaluation(o->newton, NULL, NULL, NULL, &gnorm, &valid));
  if (o->ndefl && valid) *fnorm = gnorm;
  PetscFunctionReturn(0);
}

/* GMRES failed on the products, or Newton stalled on the steps they gave: their step was refined, and the stage is
   solved again from the best iterate */
static PetscErrorCode ProductsRefined(void *ctx, PetscBool linear)
{
  Orbit               o = (Orbit)ctx;
  SNES                snes;
  SNESConvergedReason reason;
  PetscReal           h;

  PetscFunctionBeginUser;
  PetscCall(NewtonGetSNES(o->newton, &snes));
  PetscCall(SNESGetConvergedReason(snes, &reason));
  PetscCall(StrobeGetDerivativeStep(o->strobe, &h));
  PetscCall(PetscInfo(
      snes, "%s: products now central at relative step %g, stage %" PetscInt_FMT " again from the best iterate\n",
      SNESConvergedReasons[reason], (double)h, o->stage));
  o->info.fd_refinements++;
  PetscFunctionReturn(0);
}

PetscErrorCode OrbitCreate(Strobe strobe, Orbit *orbit)
{
  Orbit      o;
  Integrator in;

  PetscFunctionBeginUser;
  PetscCall(PetscCalloc1(1, &o));
  o->strobe = strobe;
  PetscCall(StrobeGetIntegrator(strobe, &in));
  PetscCall(IntegratorGetFilament(in, &o->fil));
  o->rtol      = 1e-8;
  o->atol      = -1; /* set from m below */
  o->guess_amp = 10;
  o->stagnation = 5; /* deflated Newton can creep for 3-4 iterations before it converges (tests/cont.cmake, cont_pd) */
  o->adapt_tol    = PETSC_TRUE;
  o->error_budget = PETSC_TRUE;
  PetscCall(PetscStrncpy(o->guess, "evolve:20", sizeof(o->guess)));
  PetscCall(OrbitSetOptionsPrefix(o, "orbit_")); /* the default: the programs' -orbit_* (orbitfind, orbitcont) */
  PetscCall(NewtonCreate(strobe, 0, &o->newton));
  {
    const NewtonOps ops = {.residual = DeflateResidual, .product = DeflateProduct, .norms = UndeflatedNorms,
                           .refined = ProductsRefined};
    PetscCall(NewtonSetOps(o->newton, &ops, o));
  }
  PetscCall(NewtonSetStopOnSignal(o->newton, PETSC_TRUE));
  PetscCall(NewtonSetRefineOnStall(o->newton, PETSC_TRUE));
  PetscCall(NewtonSetRestartFromBest(o->newton, PETSC_TRUE));
  *orbit = o;
  PetscFunctionReturn(0);
}

/* The prefix of the Orbit's options, as StrobeSetOptionsPrefix: OrbitSetFromOptions reads -<prefix>rtol,
   -<prefix>guess, ...; NULL or "" clears it. The messages name the options with the programs' prefix orbit_. */
PetscErrorCode OrbitSetOptionsPrefix(Orbit o, const char prefix[])
{
  PetscFunctionBeginUser;
  PetscCheck(!prefix || prefix[0] != '-', PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
             "OrbitSetOptionsPrefix(%s): the prefix must not begin with a hyphen", prefix);
  PetscCall(PetscFree(o->prefix));
  if (prefix && prefix[0]) PetscCall(PetscStrallocpy(prefix, &o->prefix));
  PetscFunctionReturn(0);
}

PetscErrorCode OrbitSetFromOptions(Orbit o)
{
  char      guess[sizeof(o->guess)] = "";
  PetscBool flg;

  PetscFunctionBeginUser;
  PetscCall(StrobeGetSize(o->strobe, &o->m));
  PetscCall(StrobeGetPeriods(o->strobe, &o->p));
  PetscCall(FilamentGetStateSize(o->fil, &o->n));
  if (o->atol < 0) o->atol = 1e-10 * o->m;
  for (PetscInt i = 0; i < o->ndefl_files; i++) PetscCall(PetscFree(o->defl_files[i]));
  o->ndefl_files = 16;
  PetscOptionsBegin(PETSC_COMM_SELF, o->prefix, "Periodic orbit (Newton-Krylov)", "Orbit");
  PetscCall(OFOptionsReal("-rtol", "Converged when |F^p(x) - x| <= rtol |x| (> 0)", "", o->rtol, &o->rtol, NULL));
  PetscCall(OFOptionsReal("-atol",
                          "... or when |F^p(x) - x| <= atol, for the straight orbit x = 0 (> 0; default 1e-10 times "
                          "the number of unknowns)",
                          "", o->atol, &o->atol, NULL));
  PetscCall(OFOptionsString("-guess", "Initial guess: evolve:<n periods>, file:<path.h5>[:row], mode:<k> or straight",
                            "", o->guess, guess, sizeof(guess), &flg));
  if (flg) PetscCall(PetscStrncpy(o->guess, guess, sizeof(o->guess)));
  PetscCall(OFOptionsReal("-guess_amplitude", "Curvature amplitude (1/L) of a mode:<k> guess", "", o->guess_amp,
                          &o->guess_amp, NULL));
  PetscCall(PetscOptionsBool("-adapt_tol",
                             "Newton in stages of map accuracy: integrator rtol 1e-7, 1e-9 (each only if > 10x looser "
                             "than the requested), then the requested one",
                             "", o->adapt_tol, &o->adapt_tol, NULL));
  PetscCall(OFOptionsInt("-stagnation",
                         "Stop Newton when this many iterations reduced the residual less than 2x (>= 0; 0: never)", "",
                         o->stagnation, &o->stagnation, NULL));
  PetscCall(PetscOptionsBool("-error_budget", "Estimate the map error at the orbit by one map at integrator rtol/100",
                             "", o->error_budget, &o->error_budget, NULL));
  PetscCall(OFOptionsStringArray("-deflate",
                                 "Comma-separated orbit files (their whole cycles) or file:k states deflated (a new "
                                 "solve avoids them)", "",
                                 o->defl_files, &o->ndefl_files, &flg));
  PetscOptionsEnd();
  if (!flg) o->ndefl_files = 0;
  {
    const char *P = o->prefix ? o->prefix : "";
    PetscCheck(o->rtol > 0 && o->atol > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
               "-%srtol %g -%satol %g: must be > 0", P, (double)o->rtol, P, (double)o->atol);
    PetscCheck(o->stagnation >= 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
               "-%sstagnation %" PetscInt_FMT ": must be >= 0 (0: never stop for stagnation)", P, o->stagnation);
  }
  PetscCall(NewtonSetStagnation(o->newton, o->stagnation));
  PetscCall(NewtonSetFromOptions(o->newton));
  o->guess_pending = PETSC_TRUE; /* computed lazily: -help and programs that set their own guess pay nothing */
  PetscFunctionReturn(0);
}

/* The orbit of a -orbit_deflate file, read through pos[] (the filament's state size). "path:k" names one state; a bare
   path of an orbitfind file deflates every state of its cycle (/orbit/positions, one row a period), so that a period-p
   orbit is not found again one period on. */
static PetscErrorCode AddDeflationFile(Orbit o, const char *spec, PetscReal pos[])
{
  char      group[32];
  PetscInt  rows = 1, cols;
  PetscReal *row;

  PetscFunctionBeginUser;
  IOCallOption("-orbit_deflate", IOReadState(o->fil, spec, pos, NULL, group, sizeof(group)));
  if (!strchr(spec, ':') && !strcmp(group, "/orbit")) {
    IOCallOption("-orbit_deflate", IOReadTableRow(spec, "/orbit", "positions", 0, &rows, &cols, &row));
    PetscCall(PetscFree(row));
  }
  for (PetscInt k = 0; k < rows; k++) {
    PetscCheck(o->ndefl < ORBIT_MAX_DEFLATED, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
               "-orbit_deflate: at most %d deflated states", ORBIT_MAX_DEFLATED);
    if (k) {
      char one[PETSC_MAX_PATH_LEN + 16];
      PetscCall(PetscSNPrintf(one, sizeof(one), "%s:%" PetscInt_FMT, spec, k));
      IOCallOption("-orbit_deflate", IOReadState(o->fil, one, pos, NULL, NULL, 0));
    }
    PetscCall(StrobeFromPositions(o->strobe, pos, &o->defl[o->ndefl * o->m]));
    o->dradius2[o->ndefl] = -1;
    o->ndefl++;
  }
  PetscFunctionReturn(0);
}

/* The solution and work arrays, the Newton layer's, and the orbits of the -orbit_deflate files. Called by the
   functions that need it where the program did not. */
PetscErrorCode OrbitSetUp(Orbit o)
{
  SNES snes;

  PetscFunctionBeginUser;
  if (o->setup) PetscFunctionReturn(0);
  PetscCheck(o->m > 0, PETSC_COMM_SELF, PETSC_ERR_ORDER, "call OrbitSetFromOptions() first");
  o->setup = PETSC_TRUE;
  PetscCall(PetscMalloc2(ORBIT_MAX_DEFLATED * o->m, &o->defl, (o->p + 1) * o->n, &o->states));
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, o->m, &o->x));
  PetscCall(NewtonSetUp(o->newton));
  PetscCall(NewtonGetSNES(o->newton, &snes));
  PetscCall(SNESSetConvergenceHistory(snes, o->hist, o->hist_its, 256, PETSC_FALSE));
  if (o->ndefl_files) { /* pos is freed also after an error (an unreadable file: a user error that ends the program) */
    PetscReal     *pos;
    PetscErrorCode ierr = 0;
    PetscCall(PetscMalloc1(o->n, &pos));
    for (PetscInt i = 0; i < o->ndefl_files && !ierr; i++) ierr = AddDeflationFile(o, o->defl_files[i], pos);
    PetscCall(PetscFree(pos));
    PetscCall(ierr); /* reported already */
  }
  PetscFunctionReturn(0);
}

PetscErrorCode OrbitAddDeflation(Orbit o, const PetscReal x[])
{
  PetscFunctionBeginUser;
  PetscCall(OrbitAddDeflationRadius(o, x, -1));
  PetscFunctionReturn(0);
}

/* radius > 0: the repulsion acts within that distance of x (e.g. a branch switch seeks an orbit close to x);
   otherwise on the scale max(|x|, 1) of the orbit itself. */
PetscErrorCode OrbitAddDeflationRadius(Orbit o, const PetscReal x[], PetscReal radius)
{
  PetscFunctionBeginUser;
  PetscCall(OrbitSetUp(o));
  PetscCheck(o->ndefl < ORBIT_MAX_DEFLATED, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "at most %d deflated states",
             ORBIT_MAX_DEFLATED);
  PetscCall(PetscArraycpy(&o->defl[o->ndefl * o->m], x, o->m));
  o->dradius2[o->ndefl] = radius > 0 ? radius * radius : -1;
  o->ndefl++;
  PetscFunctionReturn(0);
}

PetscErrorCode OrbitSetGuess(Orbit o, const PetscReal x[])
{
  PetscScalar *a;

  PetscFunctionBeginUser;
  PetscCall(OrbitSetUp(o));
  PetscCall(VecGetArrayWrite(o->x, &a));
  PetscCall(PetscArraycpy(a, x, o->m));
  PetscCall(VecRestoreArrayWrite(o->x, &a));
  PetscCall(PetscStrncpy(o->guess, "given", sizeof(o->guess)));
  o->guess_note[0] = '\0';
  o->guess_period  = 0;
  o->guess_pending = PETSC_FALSE;
  PetscFunctionReturn(0);
}

/* How the free evolution of an evolve:<n> guess ended, by the phase classifier of the sweeps (phase.c, default
   thresholds) on its period-end curvatures. A state of period q lies near orbits of period q and its multiples
   only: a two-period attractor has no period-1 orbit next to it, and Newton for -p 1 from it starts far away and
   wanders. That is worth saying before the solve, with the period that would start close. */
static PetscErrorCode OrbitGuessPhase(Orbit o, const char *spec, PetscInt nper, const PetscReal kappa[])
{
  const PetscInt qmax = PetscMin(PetscMin(PHASE_MAX_PERIOD_LIMIT, PetscMax(4, o->p)), nper - 1); /* lags looked at */
  Phase          ph;
  PhaseResult    r;
  size_t         l;
  PetscInt       N;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetBeads(o->fil, &N, NULL));
  PetscCall(PhaseCreate(PETSC_COMM_SELF, &ph));
  PetscCall(PhaseSetMaxPeriod(ph, qmax));
  PetscCall(PhaseClassify(ph, nper, 1, N - 2, kappa, NULL, NULL, &r));
  PetscCall(PhaseDestroy(&ph));
  PetscCall(PetscSNPrintf(o->guess_note, sizeof(o->guess_note),
                          "free evolution over %" PetscInt_FMT
                          " periods ends %s (|kappa|_2 %.3g/L), return error at lag 1..%" PetscInt_FMT ":",
                          nper, PhaseTypes[r.phase], (double)r.amplitude, qmax));
  for (PetscInt q = 1; q <= qmax; q++) {
    PetscCall(PetscStrlen(o->guess_note, &l));
    PetscCall(PetscSNPrintf(o->guess_note + l, sizeof(o->guess_note) - l, " %.2g", (double)r.ret[q - 1]));
  }
  if (r.phase != PHASE_STRAIGHT && r.period > 0 && o->p % r.period) {
    const PetscInt lp = PetscMin(o->p, qmax); /* the lag of the requested period, or the longest one looked at */
    o->guess_period   = r.period;
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "Warning: -orbit_guess %s: the free evolution has settled on period %" PetscInt_FMT
                          " (return error %.2g at lag %" PetscInt_FMT ", %.2g at lag %" PetscInt_FMT
                          "), which does not divide -p %" PetscInt_FMT ": no orbit of period %" PetscInt_FMT
                          " need be near it, and Newton may wander; -p %" PetscInt_FMT " starts next to one\n",
                          spec, r.period, (double)r.ret[r.period - 1], r.period, (double)r.ret[lp - 1], lp, o->p, o->p,
                          r.period));
  }
  PetscFunctionReturn(0);
}

/* The guess of spec: positions R and the unknowns x (work space of the caller, which frees it and *pends also
   after an error: a bad spec or an unreadable file is a user error that ends the program, and -malloc_dump then
   lists nothing). *pends, *pnper: evolve:<n>'s curvature at the n + 1 period ends and n. */
static PetscErrorCode GuessFromString(Orbit o, const char *spec, PetscReal R[], PetscReal x[], PetscReal **pends,
                                      PetscInt *pnper)
{
  PetscReal  T;
  Integrator in;
  PetscInt   N;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetBeads(o->fil, &N, NULL));
  PetscCall(StrobeGetIntegrator(o->strobe, &in));
  PetscCall(FilamentGetPeriod(o->fil, &T));
  if (!strncmp(spec, "evolve:", 7)) {
    char     *end;
    long long n;
    /* 64 bits, so that a count past the PetscInt range is refused, not wrapped; the curvature at the n + 1 period
       ends is kept, (n + 1) (N - 2) values */
    const long long nmax = (long long)PETSC_MAX_INT / (N - 2) - 1;
    errno                = 0;
    n                    = strtoll(spec + 7, &end, 10);
    PetscCheck(*end == '\0' && end != spec + 7 && n >= 0, PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
               "-orbit_guess %s: evolve:<n> needs an integer n >= 0", spec);
    PetscCheck(errno != ERANGE && n <= nmax, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
               "-orbit_guess %s: out of range: evolve:<n> is at most %lld periods at -N %" PetscInt_FMT, spec, nmax,
               N);
    const PetscInt nper = (PetscInt)n;
    PetscReal     *ends, rtol, atol;
    *pnper = nper;
    PetscCall(FilamentInitialState(o->fil, R));
    PetscCall(StrobeGetAccuracy(o->strobe, &rtol, &atol));
    if (rtol < 1e-6) PetscCall(StrobeSetAccuracy(o->strobe, 1e-6, atol * 1e-6 / rtol)); /* a guess needs no more */
    PetscCall(PetscMalloc1((nper + 1) * (N - 2), pends));
    ends = *pends;
    PetscCall(FilamentCurvature(o->fil, R, ends));
    for (PetscInt k = 0; k < nper; k++) {
      PetscCall(IntegratorIntegrate(in, k * T, (k + 1) * T, R, R));
      PetscCall(FilamentCurvature(o->fil, R, &ends[(k + 1) * (N - 2)]));
    }
    PetscCall(StrobeSetAccuracy(o->strobe, PETSC_DEFAULT, PETSC_DEFAULT));
    PetscCall(StrobeFromPositions(o->strobe, R, x));
  } else if (!strncmp(spec, "file:", 5)) {
    PetscReal t;
    IOCallOption("-orbit_guess", IOReadState(o->fil, spec + 5, R, &t, NULL, 0));
    if (PetscAbsReal(t / T - PetscFloorReal(t / T + 0.5)) > 1e-9)
      PetscCall(PetscPrintf(
          PETSC_COMM_SELF,
          "Warning: -orbit_guess %s is at t = %g, not a multiple of the period; its forcing phase is ignored\n", spec,
          (double)t));
    PetscCall(StrobeFromPositions(o->strobe, R, x));
  } else if (!strncmp(spec, "mode:", 5)) {
    char          *end;
    long long      kin;
    PetscInt       k;
    PetscReal     *kappa;
    errno = 0;
    kin   = strtoll(spec + 5, &end, 10); /* 64 bits: a k past the PetscInt range is refused, not wrapped */
    PetscCheck(*end == '\0' && end != spec + 5 && kin >= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
               "-orbit_guess %s: mode:<k> needs an integer k >= 1", spec);
    PetscCheck(errno != ERANGE && kin <= PETSC_MAX_INT, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
               "-orbit_guess %s: out of range: mode:<k> is at most %d", spec, (int)PETSC_MAX_INT);
    k = (PetscInt)kin;
    PetscCall(PetscMalloc1(N - 2, &kappa));
    for (PetscInt i = 1; i < N - 1; i++) kappa[i - 1] = o->guess_amp * PetscSinReal(k * PETSC_PI * i / (N - 1));
    PetscCall(FilamentFromCurvature(o->fil, kappa, R));
    PetscCall(StrobeFromPositions(o->strobe, R, x));
    PetscCall(PetscFree(kappa));
  } else if (!strcmp(spec, "straight")) { /* the straight orbit along -init_angle, without perturbation */
    PetscReal *kappa;
    PetscCall(PetscCalloc1(N - 2, &kappa));
    PetscCall(FilamentFromCurvature(o->fil, kappa, R));
    PetscCall(StrobeFromPositions(o->strobe, R, x));
    PetscCall(PetscFree(kappa));
  } else
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
            "-orbit_guess %s: must be evolve:<n>, file:<path.h5>[:row], mode:<k> or straight", spec);
  PetscFunctionReturn(0);
}

PetscErrorCode OrbitSetGuessFromString(Orbit o, const char *spec_in)
{
  PetscReal     *R, *x;
  PetscReal     *ends = NULL; /* evolve:<n>: the curvature at the n + 1 period ends, for OrbitGuessPhase() */
  PetscInt       nper = 0;
  char           spec[sizeof(o->guess)]; /* a copy: spec_in may be o->guess, which OrbitSetGuess() overwrites */
  PetscErrorCode ierr;

  PetscFunctionBeginUser;
  PetscCall(PetscStrncpy(spec, spec_in, sizeof(spec)));
  PetscCall(PetscMalloc2(o->n, &R, o->m, &x));
  ierr = GuessFromString(o, spec, R, x, &ends, &nper);
  if (ierr) { /* reported already */
    PetscCall(PetscFree(ends));
    PetscCall(PetscFree2(R, x));
    PetscCall(ierr);
  }
  PetscCall(OrbitSetGuess(o, x)); /* clears the note of an earlier guess */
  PetscCall(PetscStrncpy(o->guess, spec, sizeof(o->guess)));
  if (nper >= 2) PetscCall(OrbitGuessPhase(o, spec, nper, ends));
  PetscCall(PetscFree(ends));
  PetscCall(PetscFree2(R, x));
  PetscFunctionReturn(0);
}

/* After a failed solve the best iterate may lie where the map at the final tolerance cannot be evaluated (it was
   accepted by a looser stage, or is the point a trial step failed from): such a failure is noted, not raised, so
   that the best iterate is still reported and saved. After a converged solve a failure is an error. */
static PetscErrorCode GuardedCall(Orbit o, PetscErrorCode ierr, PetscBool *ok)
{
  PetscFunctionBeginUser;
  PetscCall(PetscPopErrorHandler());
  *ok = (PetscBool)(ierr == 0);
  if (ierr) {
    const char *text;
    char       *specific;
    PetscCall(PetscErrorMessage(ierr, &text, &specific));
    PetscCall(PetscStrncpy(o->map_failure, specific ? specific : text, sizeof(o->map_failure)));
    o->map_failures++;
  }
  PetscFunctionReturn(0);
}
#define OrbitGuarded(o, call, ok) \
  do { \
    if ((o)->info.converged) { \
      PetscCall(call); \
      *(ok) = PETSC_TRUE; \
    } else { \
      PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, NULL)); \
      PetscCall(GuardedCall((o), (call), (ok))); \
    } \
  } while (0)

static PetscReal Norm(PetscInt m, const PetscReal *a, const PetscReal *b)
{
  PetscReal s = 0;
  for (PetscInt k = 0; k < m; k++) s += (a[k] - b[k]) * (a[k] - b[k]);
  return PetscSqrtReal(s);
}

/* The deflated residual is not finite at a deflated state: a guess on one is a user error, not a Newton failure */
static PetscErrorCode CheckGuessNotDeflated(Orbit o)
{
  const PetscScalar *x;
  PetscInt           hit = -1;

  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(o->x, &x));
  for (PetscInt i = 0; i < o->ndefl && hit < 0; i++) {
    PetscReal d2, n2;
    DeflatedDistance(o, i, x, &d2, &n2);
    if (d2 <= PETSC_MACHINE_EPSILON * PETSC_MACHINE_EPSILON * PetscMax(n2, 1)) hit = i;
  }
  PetscCall(VecRestoreArrayRead(o->x, &x));
  PetscCheck(hit < 0, PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
             "-orbit_guess %s: the guess is deflated state %" PetscInt_FMT
             " (-orbit_deflate); Newton cannot start on a deflated state: start elsewhere",
             o->guess, hit);
  PetscFunctionReturn(0);
}

PetscErrorCode OrbitSolve(Orbit o)
{
  PetscReal      rtol, atol;
  PetscLogDouble t0, t1;
  PetscInt       maps0, tan0, lin0, its, lits;
  PetscReal     *xk, *x0, best;
  Vec            xbest;
  SNES           snes;
  const PetscScalar *x;
  const PetscInt n = o->n;
  PetscInt       N;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetBeads(o->fil, &N, NULL));
  PetscCall(OrbitSetUp(o));
  if (o->guess_pending) PetscCall(OrbitSetGuessFromString(o, o->guess));
  PetscCall(CheckGuessNotDeflated(o));
  PetscCall(PetscTime(&t0));
  PetscCall(StrobeGetEvaluations(o->strobe, &maps0));
  PetscCall(StrobeGetTangentCounts(o->strobe, &tan0, &lin0));
  PetscCall(StrobeGetAccuracy(o->strobe, &rtol, &atol));
  PetscCall(NewtonGetSNES(o->newton, &snes));
  PetscCall(
      SNESSetConvergenceHistory(snes, o->hist, o->hist_its, 256, PETSC_FALSE)); /* one history per solve, all stages */
  /* Stages of map accuracy (inexact Newton in the map too): far from the orbit the map need not be accurate to
     1e-10. Stage i integrates at rtol_i (1e-7, 1e-9) and stops at |N|/|x| <= 1e3 rtol_i (rodas5p's map error is
     60-100 rtol at N = 256, 640 rtol at N = 64, ~1e3 rtol at N = 32, bench/RESULTS.md). A stage runs only when it is
     > 10x looser than the requested rtol (at rtol 1e-10 the 1e-9 stage is skipped, at the default 5e-11 it runs); the
     last stage runs at the requested tolerance to -orbit_rtol. Each stage is a fresh SNESSolve from the previous
     iterate, so SNES never compares residuals of two different maps. */
  its = lits = 0;
  o->info.fd_refinements = 0;
  /* A guess read from a file may be an orbit already (a restart, a continuation's start): its relative residual with
     the final map skips the stages whose target it meets. Their loose maps would move it: at N = 256, p = 2 the map at
     rtol 1e-7 is 2e-4 (relative) from the accurate one, above that stage's target of 1e-4, and Newton would spend 3
     iterations there on an orbit converged to 9e-11. */
  PetscReal r_guess = -1;
  {
    PetscBool file;
    PetscCall(PetscStrncmp(o->guess, "file:", 5, &file));
    if (o->adapt_tol && file && 1e-7 > 10 * rtol) { /* only where a looser stage would run (the loop's own condition) */
      PetscReal *xg, *yg, nx = 0;
      PetscBool  ok;
      char       why[256];
      PetscCall(PetscMalloc2(o->m, &xg, o->m, &yg));
      PetscCall(VecGetArrayRead(o->x, &x));
      PetscCall(PetscArraycpy(xg, x, o->m));
      PetscCall(VecRestoreArrayRead(o->x, &x));
      PetscCall(StrobeTryApply(o->strobe, xg, yg, &ok, why, sizeof(why)));
      for (PetscInt k = 0; k < o->m; k++) nx += xg[k] * xg[k];
      if (ok) r_guess = Norm(o->m, yg, xg) / PetscMax(PetscSqrtReal(nx), PETSC_SMALL);
      PetscCall(PetscFree2(xg, yg));
    }
  }
  for (PetscInt stage = 0; stage < 3; stage++) {
    const PetscReal srtol = stage == 0 ? 1e-7 : (stage == 1 ? 1e-9 : rtol);
    PetscInt        i1, l1;
    if (stage < 2 && (!o->adapt_tol || srtol <= 10 * rtol)) continue;
    if (stage < 2 && r_guess >= 0 && r_guess <= 1e3 * srtol) continue; /* the guess meets this stage's target already */
    PetscCall(StrobeSetAccuracy(o->strobe, srtol, atol * srtol / rtol));
    PetscCall(NewtonSetTolerances(o->newton, stage < 2 ? PetscMax(o->rtol, 1e3 * srtol) : o->rtol, o->atol));
    o->stage              = stage;
    o->map_failures       = 0;
    o->states_unevaluated = PETSC_FALSE;
    /* the best iterate is that of the stage's last try, judged with its own map. Where GMRES failed on the products,
       or Newton stalled on the steps they gave, their step is refined and the stage solved again from it (N = 64, the
       period-2 orbit past its fold from a point at 4.18e5: forward differences at 1e-5 stall at a residual of 3.6e-4
       and their GMRES breaks down from another start; central at 1e-6 converges in 4 iterations). A stall at the
       map's noise floor costs one more try; a line search that failed because the map failed at its trial points is
       not the products' doing. */
    PetscCall(NewtonSolve(o->newton, o->x));
    PetscCall(NewtonGetConvergedReason(o->newton, &o->info.reason));
    PetscCall(NewtonGetIterations(o->newton, &i1, &l1));
    its += i1;
    lits += l1;
    if (o->info.reason < 0) break;
  }
  PetscCall(StrobeSetAccuracy(o->strobe, PETSC_DEFAULT, PETSC_DEFAULT));
  o->info.converged = (PetscBool)(o->info.reason > 0);
  o->info.newton    = its;
  o->info.gmres     = lits;
  PetscCall(NewtonGetBest(o->newton, &best, &xbest));
  if (!o->info.converged) PetscCall(VecCopy(xbest, o->x)); /* keep the best iterate, never the last wanderer */
  /* the residual of the solution, re-evaluated with adaptive steps outside the solver */
  PetscCall(VecGetArrayRead(o->x, &x));
  PetscCall(PetscMalloc2(o->m, &xk, o->m, &x0));
  PetscCall(PetscArraycpy(x0, x, o->m));
  PetscCall(VecRestoreArrayRead(o->x, &x));
  {
    PetscReal z = 0;
    for (PetscInt k = 0; k < o->m; k++) z += x0[k] * x0[k];
    o->info.xnorm = PetscSqrtReal(z);
  }
  {
    PetscBool ok;
    OrbitGuarded(o, StrobeApply(o->strobe, x0, xk), &ok);
    /* unevaluable at the final tolerance: the best relative residual the solver saw (at its stage's tolerance) */
    o->info.residual = ok ? Norm(o->m, xk, x0) : best;
    o->info.map_error = -1;
    if (o->error_budget && ok) { /* the map error at the orbit: the same map at a 100x tighter tolerance */
      PetscReal *xt;
      PetscCall(PetscMalloc1(o->m, &xt));
      PetscCall(StrobeSetAccuracy(o->strobe, rtol / 100, atol / 100));
      OrbitGuarded(o, StrobeApply(o->strobe, x0, xt), &ok);
      PetscCall(StrobeSetAccuracy(o->strobe, PETSC_DEFAULT, PETSC_DEFAULT));
      if (ok) o->info.map_error = Norm(o->m, xt, xk);
      PetscCall(PetscFree(xt));
    }
  }
  /* stroboscopic states, rotation and displacement; the smallest q dividing p with F^q(x) = x */
  {
    PetscBool ok;
    OrbitGuarded(o, StrobeOrbitStates(o->strobe, x0, o->states, &o->info.rotation, o->info.displacement), &ok);
    if (!ok) { /* every row is the best iterate itself (the file's row 0 is what a restart reads) */
      PetscCall(StrobeToPositions(o->strobe, x0, o->states));
      for (PetscInt k = 1; k <= o->p; k++) PetscCall(PetscArraycpy(&o->states[k * n], o->states, n));
      o->info.rotation = o->info.displacement[0] = o->info.displacement[1] = o->info.displacement[2] = 0;
      o->states_unevaluated = PETSC_TRUE;
    }
  }
  o->info.minimal_period = o->p;
  for (PetscInt q = 1; q < o->p; q++) {
    if (o->p % q) continue;
    PetscCall(StrobeFromPositions(o->strobe, &o->states[q * n], xk));
    if (Norm(o->m, xk, x0) <= PetscMax(1e3 * o->info.residual, 1e-6 * PetscMax(o->info.xnorm, o->atol / o->rtol))) {
      o->info.minimal_period = q;
      break;
    }
  }
  o->info.kappa_max   = 0;
  o->info.energy_bend = 0;
  o->info.strain_max  = 0;
  for (PetscInt k = 0; k <= o->p; k++) { /* state p: integrated, with the bonds as the dynamics left them */
    PetscReal eb, es, st, *kap;
    PetscCall(PetscMalloc1(N - 2, &kap));
    PetscCall(FilamentCurvature(o->fil, &o->states[k * n], kap));
    for (PetscInt i = 0; i < N - 2; i++) o->info.kappa_max = PetscMax(o->info.kappa_max, PetscAbsReal(kap[i]));
    PetscCall(FilamentEnergy(o->fil, &o->states[k * n], &eb, &es));
    PetscCall(FilamentBondStrain(o->fil, &o->states[k * n], &st));
    o->info.energy_bend = PetscMax(o->info.energy_bend, eb);
    o->info.strain_max  = PetscMax(o->info.strain_max, st);
    PetscCall(PetscFree(kap));
  }
  PetscCall(PetscFree2(xk, x0));
  PetscCall(StrobeGetEvaluations(o->strobe, &o->info.maps));
  o->info.maps -= maps0;
  PetscCall(StrobeGetTangentCounts(o->strobe, &o->info.tangents, &o->info.linearizations));
  o->info.tangents -= tan0;
  o->info.linearizations -= lin0;
  PetscCall(PetscTime(&t1));
  o->info.wall = t1 - t0;
  PetscFunctionReturn(0);
}

PetscErrorCode OrbitGetInfo(Orbit o, OrbitInfo *info)
{
  PetscFunctionBeginUser;
  *info = o->info;
  PetscFunctionReturn(0);
}

PetscErrorCode OrbitGetSolution(Orbit o, Vec *x)
{
  PetscFunctionBeginUser;
  PetscCall(OrbitSetUp(o));
  if (o->guess_pending) PetscCall(OrbitSetGuessFromString(o, o->guess)); /* before OrbitSolve(): the guess */
  *x = o->x;
  PetscFunctionReturn(0);
}

PetscErrorCode OrbitGetStates(Orbit o, const PetscReal **Rk)
{
  PetscFunctionBeginUser;
  *Rk = o->states;
  PetscFunctionReturn(0);
}

PetscErrorCode OrbitGetSNES(Orbit o, SNES *snes)
{
  PetscFunctionBeginUser;
  PetscCall(NewtonGetSNES(o->newton, snes));
  PetscFunctionReturn(0);
}

/* What a failed Newton solve means and what to change, from the SNES reason, the last KSP reason and the residual
   history (stagnation: less than a factor 10 over the last 2 iterations). Empty when converged. */
static PetscErrorCode OrbitDiagnosis(Orbit o, char *buf, size_t len)
{
  SNES                snes;
  KSP                 ksp;
  KSPConvergedReason  kr;
  PetscInt            kits, nh, maxit, trial_failures;
  PetscReal          *h, h_now, best;
  PetscBool           stagnant, stagnated;
  const char         *trial_failure;
  SNESConvergedReason r = o->info.reason;

  PetscFunctionBeginUser;
  buf[0] = 0;
  if (o->info.converged) PetscFunctionReturn(0);
  PetscCall(StrobeGetDerivativeStep(o->strobe, &h_now));
  PetscCall(NewtonGetSNES(o->newton, &snes));
  PetscCall(NewtonGetTrialFailures(o->newton, &trial_failures, &trial_failure));
  PetscCall(NewtonGetStagnated(o->newton, &stagnated));
  PetscCall(NewtonGetBest(o->newton, &best, NULL));
  PetscCall(SNESGetKSP(snes, &ksp));
  PetscCall(KSPGetConvergedReason(ksp, &kr));
  PetscCall(KSPGetIterationNumber(ksp, &kits));
  PetscCall(SNESGetTolerances(snes, NULL, NULL, NULL, &maxit, NULL));
  PetscCall(SNESGetConvergenceHistory(snes, &h, NULL, &nh));
  stagnant = (PetscBool)(nh >= 3 && h[nh - 1] > 0.1 * h[nh - 3]);
  if (trial_failures && r == SNES_DIVERGED_LINE_SEARCH)
    r = SNES_DIVERGED_FUNCTION_DOMAIN; /* the line search failed because of it */
  switch (r) {
  case SNES_DIVERGED_FUNCTION_DOMAIN:
    PetscCall(
        PetscSNPrintf(buf, len,
                      "the map could not be evaluated at a Newton trial point (%" PetscInt_FMT
                      " failure(s); the last: %s). The Newton step left the region where the integration succeeds: "
                      "damp it (-snes_linesearch_type bt -snes_linesearch_damping 0.5, or -snes_type newtontr), start "
                      "closer (-orbit_guess evolve:<more periods>), or change the integrator setting the message names",
                      trial_failures, trial_failure));
    break;
  case SNES_DIVERGED_LINEAR_SOLVE:
    PetscCall(PetscSNPrintf(
        buf, len,
        "GMRES did not solve the Newton system (KSP %s after %" PetscInt_FMT
        " iterations%s). D F^p - I is near-singular or its frozen-step derivative is noisy or inconsistent: tighten "
        "-integ_ts_rtol, try another -orbit_fd_h / -orbit_fd_h_min, raise -ksp_max_it / -ksp_gmres_restart or loosen "
        "-ksp_rtol; near a straight orbit use -orbit_space curvature",
        KSPConvergedReasons[kr], kits,
        kr == KSP_DIVERGED_BREAKDOWN || kr == KSP_DIVERGED_BREAKDOWN_BICG
            ? ": GMRES broke down, the Krylov space stopped growing"
            : (kr == KSP_DIVERGED_ITS ? ": the iteration limit -ksp_max_it was reached" : "")));
    break;
  case SNES_DIVERGED_LOCAL_MIN:
    if (stagnated) {
      PetscCall(PetscSNPrintf(buf, len,
                              "stagnation: stopped early, the last -orbit_stagnation %" PetscInt_FMT
                              " Newton iterations reduced |F^p(x) - x| less than 2x (last residual %.3e, best %.3e). "
                              "The residual sits at the map's noise floor or Newton is lost: tighten -integ_ts_rtol, "
                              "loosen -orbit_rtol, or try another guess (-orbit_stagnation 0 never stops)",
                              o->stagnation, nh ? (double)h[nh - 1] : -1.0, (double)best));
      break;
    }
    /* fall through */
  case SNES_DIVERGED_LINE_SEARCH:
  case SNES_DIVERGED_TR_DELTA:
    PetscCall(PetscSNPrintf(buf, len,
                            "stagnation: the Newton direction no longer reduces |F^p(x) - x| (last residual %.3e). The "
                            "map is too inaccurate for -orbit_rtol %g, or the guess is outside the orbit's basin: "
                            "tighten -integ_ts_rtol, loosen -orbit_rtol, try -snes_type newtontr, or another guess",
                            nh ? (double)h[nh - 1] : -1.0, (double)o->rtol));
    break;
  case SNES_DIVERGED_MAX_IT:
    PetscCall(PetscSNPrintf(buf, len,
                            "no convergence in -snes_max_it %" PetscInt_FMT " Newton iterations (last residual %.3e)%s",
                            maxit, nh ? (double)h[nh - 1] : -1.0,
                            stagnant ? ": stagnation, the residual fell less than 10x over the last 2 iterations; the "
                                       "map is too inaccurate for -orbit_rtol or the guess is outside the basin: "
                                       "tighten -integ_ts_rtol, loosen -orbit_rtol, or try another guess"
                                     : ": Newton was still converging; raise -snes_max_it"));
    break;
  case SNES_DIVERGED_DTOL:
    PetscCall(PetscSNPrintf(buf, len,
                            "divergence: the residual grew beyond -snes_divergence_tolerance times the first (last "
                            "%.3e). The guess is too far from an orbit: start closer (-orbit_guess evolve:<more "
                            "periods> or file:), or damp the steps (-snes_type newtontr)",
                            nh ? (double)h[nh - 1] : -1.0));
    break;
  case SNES_DIVERGED_FNORM_NAN:
    PetscCall(PetscSNPrintf(buf, len,
                            "the residual became NaN or Inf; the map at the trial point is not finite: damp the steps "
                            "(-snes_type newtontr) or start closer"));
    break;
  default:
    PetscCall(PetscSNPrintf(buf, len, "SNES stopped with %s (last residual %.3e)", SNESConvergedReasons[r],
                            nh ? (double)h[nh - 1] : -1.0));
  }
  {
    StrobeSpace sp;
    PetscBool   straight;
    PetscCall(StrobeGetSpace(o->strobe, &sp));
    PetscCall(PetscStrcmp(o->guess, "straight", &straight));
    if (straight &&
        sp == STROBE_SPACE_CURVATURE) { /* x = 0 is an orbit exactly: its map is amplified integration noise */
      size_t l;
      PetscCall(PetscStrlen(buf, &l));
      PetscCall(PetscSNPrintf(
          buf + l, len - l,
          ". The straight orbit (x = 0 in curvature space) is an orbit exactly, whatever the residual: a very unstable "
          "one maps x = 0 to integration noise amplified by its multipliers. To take its multipliers, accept x = 0 "
          "with -orbit_atol above that residual and -orbit_adapt_tol 0 (bench/straight_dense.sh)"));
    }
    if (o->guess_period) {
      size_t l;
      PetscCall(PetscStrlen(buf, &l));
      PetscCall(PetscSNPrintf(buf + l, len - l,
                              ". The guess's free evolution had settled on period %" PetscInt_FMT
                              ", which does not divide -p %" PetscInt_FMT ": try -p %" PetscInt_FMT,
                              o->guess_period, o->p, o->guess_period));
    }
  }
  if (o->info.fd_refinements) {
    size_t l;
    PetscCall(PetscStrlen(buf, &l));
    PetscCall(PetscSNPrintf(buf + l, len - l,
                            ". This was with the products' step refined %" PetscInt_FMT
                            " time(s), to %g relative (central; floor -orbit_fd_h_min)",
                            o->info.fd_refinements, (double)h_now));
  }
  if (o->states_unevaluated) {
    size_t l;
    PetscCall(PetscStrlen(buf, &l));
    PetscCall(PetscSNPrintf(buf + l, len - l,
                            ". The map could not be evaluated at the best iterate at the final tolerance (%s): its "
                            "residual is the solver's, every state row is the best iterate",
                            o->map_failure));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode OrbitView(Orbit o, PetscViewer v)
{
  OrbitInfo      *info = &o->info;
  PetscInt        nh;
  PetscReal      *h;
  SNES            snes;
  StrobeSpace     space;
  IntegratorStats st;
  Integrator      in;
  PetscBool       reset;
  char            defl[64] = "";

  PetscFunctionBeginUser;
  PetscCall(StrobeGetSpace(o->strobe, &space));
  PetscCall(StrobeGetIntegrator(o->strobe, &in));
  PetscCall(IntegratorGetStats(in, &st));
  if (o->ndefl) PetscCall(PetscSNPrintf(defl, sizeof(defl), ", %" PetscInt_FMT " state(s) deflated", o->ndefl));
  /* A curvature fixed point whose filament returns turned solves the paper's reset map only: say so first, and keep
     "CONVERGED" alone for periodic orbits of the filament. */
  reset =
      (PetscBool)(space == STROBE_SPACE_CURVATURE && info->converged && PetscAbsReal(info->rotation) > STAB_TURN_TOL);
  if (reset)
    PetscCall(PetscViewerASCIIPrintf(v,
                                     "Fixed point of the curvature (reset) map, NOT a periodic orbit of the filament: "
                                     "it returns turned by %.2e rad over %" PetscInt_FMT
                                     " period(s); -orbit_space shape finds the filament's orbits\n",
                                     (double)info->rotation, o->p));
  PetscCall(
      PetscViewerASCIIPrintf(v, "Orbit (period %" PetscInt_FMT ", %s space, %" PetscInt_FMT " unknowns, guess %s%s):\n",
                             o->p, StrobeSpaces[space], o->m, o->guess, defl));
  {
    char tan[96] = "";
    if (info->tangents)
      PetscCall(PetscSNPrintf(tan, sizeof(tan),
                              ", %" PetscInt_FMT " tangent products, %" PetscInt_FMT " linearizations replayed",
                              info->tangents, info->linearizations));
    PetscCall(PetscViewerASCIIPrintf(
        v,
        "  %s: %s after %" PetscInt_FMT " Newton and %" PetscInt_FMT " GMRES iterations, %" PetscInt_FMT
        " map evaluations%s, %.2f s\n",
        reset ? "CONVERGED TO A RESET-MAP FIXED POINT" : (info->converged ? "CONVERGED" : "NOT CONVERGED"),
        SNESConvergedReasons[info->reason], info->newton, info->gmres, info->maps, tan, (double)info->wall));
  }
  if (o->guess_note[0]) PetscCall(PetscViewerASCIIPrintf(v, "  guess: %s\n", o->guess_note));
  if (info->fd_refinements) {
    PetscReal h;
    PetscCall(StrobeGetDerivativeStep(o->strobe, &h));
    PetscCall(PetscViewerASCIIPrintf(
        v,
        "  Newton failed on the products D F^p v %" PetscInt_FMT
        " time(s) (GMRES failed or Newton stalled): their step was refined to %g relative, central differences "
        "(-orbit_fd_h, -orbit_fd_h_min), and Newton went on from the best iterate\n",
        info->fd_refinements, (double)h));
  }
  if (!info->converged) {
    char diag[2048];
    PetscCall(OrbitDiagnosis(o, diag, sizeof(diag)));
    PetscCall(PetscViewerASCIIPrintf(v, "  diagnosis: %s; the best iterate (lowest residual) is kept\n", diag));
  }
  PetscCall(NewtonGetSNES(o->newton, &snes));
  PetscCall(SNESGetConvergenceHistory(snes, &h, NULL, &nh));
  PetscCall(PetscViewerASCIIPrintf(v, "  residual history |F^p(x) - x|:"));
  for (PetscInt k = 0; k < nh; k++) PetscCall(PetscViewerASCIIPrintf(v, " %.3e", (double)h[k]));
  PetscCall(PetscViewerASCIIPrintf(
      v, "\n  residual re-evaluated outside the solver: %.3e absolute, %.3e relative to |x| = %.4e\n",
      (double)info->residual, (double)(info->residual / PetscMax(info->xnorm, PETSC_SMALL)), (double)info->xnorm));
  if (info->map_error >= 0)
    PetscCall(PetscViewerASCIIPrintf(
        v,
        "  error budget: map error at the orbit ~%.3e (%.3e relative; from a map at rtol/100), Newton residual %.3e: "
        "%s\n",
        (double)info->map_error, (double)(info->map_error / PetscMax(info->xnorm, PETSC_SMALL)), (double)info->residual,
        info->residual <= info->map_error ? "the orbit's accuracy is limited by the map, not by Newton"
                                          : "the orbit's accuracy is limited by the Newton residual"));
  if (info->minimal_period < o->p)
    PetscCall(PetscViewerASCIIPrintf(
        v, "  NOTE: this orbit has period %" PetscInt_FMT ", a divisor of the requested %" PetscInt_FMT "\n",
        info->minimal_period, o->p));
  PetscCall(PetscViewerASCIIPrintf(v, "  max |kappa| %.4e (1/L), max bending energy %.4e, max bond strain %.3e\n",
                                   (double)info->kappa_max, (double)info->energy_bend, (double)info->strain_max));
  PetscCall(PetscViewerASCIIPrintf(
      v, "  net rotation over %" PetscInt_FMT " periods %.4e rad, net centroid displacement (%.4e, %.4e) L\n", o->p,
      (double)info->rotation, (double)info->displacement[0], (double)info->displacement[1]));
  PetscCall(PetscViewerASCIIPrintf(v,
                                   "  integrator totals: %" PetscInt_FMT " steps, %" PetscInt_FMT " RHS, %" PetscInt_FMT
                                   " Jacobians, %" PetscInt_FMT " linear solves\n",
                                   st.steps, st.rhs, st.jac, st.solves));
  PetscFunctionReturn(0);
}

PetscErrorCode OrbitWrite(Orbit o, IOFile f)
{
  const PetscInt  n = o->n;
  PetscInt        N, dim;
  PetscReal      *kap;
  StrobeSpace     space;
  Integrator      in;
  char            desc[256];
  PetscReal       rtol, atol;
  PetscReal      *h;
  SNES            snes;
  PetscInt        nh;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetBeads(o->fil, &N, &dim));
  PetscCall(StrobeGetSpace(o->strobe, &space));
  PetscCall(StrobeGetIntegrator(o->strobe, &in));
  PetscCall(IntegratorGetDescription(in, desc, sizeof(desc)));
  PetscCall(IntegratorGetTolerances(in, &rtol, &atol));
  PetscCall(PetscMalloc1(o->p * (N - 2), &kap));
  for (PetscInt k = 0; k < o->p; k++) PetscCall(FilamentCurvature(o->fil, &o->states[k * n], &kap[k * (N - 2)]));
  PetscCall(IOWriteTable(f, "/orbit", "curvature", o->p, N - 2, 1, kap));
  PetscCall(IOWriteTable(f, "/orbit", "positions", o->p, N, dim, o->states));
  PetscCall(PetscFree(kap));
  PetscCall(IOWriteFilament(f, "/orbit", o->fil));
  PetscCall(IOWriteAttributeInt(f, "/orbit", "periods", o->p));
  PetscCall(IOWriteAttributeInt(f, "/orbit", "minimal_period", o->info.minimal_period));
  PetscCall(IOWriteAttributeString(f, "/orbit", "space", StrobeSpaces[space]));
  PetscCall(
      IOWriteAttributeString(f, "/orbit", "status", o->info.converged ? "converged" : "not converged (best iterate)"));
  PetscCall(IOWriteAttributeString(f, "/orbit", "snes_reason", SNESConvergedReasons[o->info.reason]));
  if (!o->info.converged) {
    char diag[2048];
    PetscCall(OrbitDiagnosis(o, diag, sizeof(diag)));
    PetscCall(IOWriteAttributeString(f, "/orbit", "diagnosis", diag));
  }
  PetscCall(IOWriteAttributeReal(f, "/orbit", "residual", o->info.residual));
  PetscCall(
      IOWriteAttributeReal(f, "/orbit", "residual_relative", o->info.residual / PetscMax(o->info.xnorm, PETSC_SMALL)));
  PetscCall(IOWriteAttributeInt(f, "/orbit", "newton_iterations", o->info.newton));
  PetscCall(IOWriteAttributeInt(f, "/orbit", "gmres_iterations", o->info.gmres));
  PetscCall(IOWriteAttributeInt(f, "/orbit", "map_evaluations", o->info.maps));
  PetscCall(IOWriteAttributeInt(f, "/orbit", "tangent_products", o->info.tangents));
  PetscCall(IOWriteAttributeReal(f, "/orbit", "wall_time", o->info.wall));
  PetscCall(IOWriteAttributeReal(f, "/orbit", "map_error_estimate", o->info.map_error));
  PetscCall(IOWriteAttributeReal(f, "/orbit", "rotation", o->info.rotation));
  PetscCall(IOWriteAttributeReal(f, "/orbit", "displacement_x", o->info.displacement[0]));
  PetscCall(IOWriteAttributeReal(f, "/orbit", "displacement_y", o->info.displacement[1]));
  PetscCall(IOWriteAttributeString(f, "/orbit", "integrator", desc));
  PetscCall(IOWriteAttributeReal(f, "/orbit", "integrator_rtol", rtol));
  PetscCall(IOWriteAttributeReal(f, "/orbit", "integrator_atol", atol));
  PetscCall(NewtonGetSNES(o->newton, &snes));
  PetscCall(SNESGetConvergenceHistory(snes, &h, NULL, &nh));
  if (nh > 0) PetscCall(IOWriteTable(f, "/orbit", "residual_history", nh, 1, 1, h));
  PetscFunctionReturn(0);
}

PetscErrorCode OrbitDestroy(Orbit *orbit)
{
  Orbit o = *orbit;

  PetscFunctionBeginUser;
  if (!o) PetscFunctionReturn(0);
  PetscCall(NewtonDestroy(&o->newton));
  PetscCall(VecDestroy(&o->x));
  PetscCall(PetscFree2(o->defl, o->states));
  for (PetscInt i = 0; i < o->ndefl_files; i++) PetscCall(PetscFree(o->defl_files[i]));
  PetscCall(PetscFree(o->prefix));
  PetscCall(PetscFree(o));
  *orbit = NULL;
  PetscFunctionReturn(0);
}

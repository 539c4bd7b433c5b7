/* Strobe: x -> F^p(x), the filament integrated over p forcing periods from forcing phase 0, in curvature or
   shape unknowns. The derivative D F^p v is a finite difference with the step sequence frozen at x: with adaptive
   steps the map is not smooth (a perturbed start picks other steps) and finite differences would carry O(tol/h)
   noise; with a frozen sequence the map is smooth and only rounding limits them. Two kinds: central,
   (F(x + h v) - F(x - h v))/(2 h), accurate to O(h^2) + O(rounding/h) (two replays; the Floquet multipliers always
   use it), and forward, (F(x + h v) - F(x))/h, O(h) + O(rounding/h) (one replay, F(x) replayed once per record),
   for Newton's products, whose accuracy needs only to keep GMRES's Newton step good (-orbit_fd_type). Both take
   the relative step -orbit_fd_h = 1e-5: the rounding of a frozen replay is ~1e-10 relative, so a smaller forward
   step is worse (quick start: 79-83 maps for h = 3e-6..3e-5, 153 for 1e-8; central 131). Where GMRES fails on
   these products, the solvers refine the step (StrobeRefineDerivativeStep) down to -orbit_fd_h_min. */
#include <strobe.h>
#include <ensemble.h>
#include <private/options.h>

const char *const StrobeSpaces[]   = {"curvature", "shape", "StrobeSpace", "STROBE_SPACE_", NULL};
const char *const StrobeFDTypes[]  = {"forward", "central", "StrobeFDType", "STROBE_FD_", NULL};
const char *const StrobeJacobians[] = {"tangent", "fd", "StrobeJacobian", "STROBE_JACOBIAN_", NULL};
const char *const StrobeTangentPaths[] = {"auto", "matrix", "stored", "StrobeTangentPath", "STROBE_TANGENT_PATH_",
                                          NULL};

/* Below this many directions StrobeTangent() takes the stored linearization (analytic Jacobian products and kept
   factors, ~25 velocities and 8 solves a step per direction), from it on the exact stage Jacobians (25 Jacobians, one
   LU and BLAS3 a step for all directions together): a Jacobian costs ~8 velocities at N = 256, so the two meet near
   here. */
#define STROBE_TANGENT_BLOCK 8

struct _p_Strobe {
  Integrator  integ;
  Filament    fil;
  char       *prefix;  /* of its options (StrobeSetOptionsPrefix; NULL: none), e.g. the programs' "orbit_" */
  StrobeSpace space;
  PetscInt    p, m, n;
  PetscBool   setupcalled;
  PetscReal   fd_h, fd_h0, fd_h_min;       /* the products' step now, the option's, the refinement's floor */
  StrobeFDType fd_type, fd_type0;          /* of Newton's products, now and the option's */
  PetscReal  *R0, *R1;                     /* work positions of a map */
  PetscReal  *xrec;                        /* the point of the step record */
  PetscReal  *xpert, *yplus, *yminus;      /* a difference's perturbed point and the maps of its two sides */
  PetscReal  *ybase;                       /* the frozen replay at the record: the base of forward differences */
  PetscBool   recorded, ybase_valid;
  PetscBool   lost;                        /* a failed StrobeTryApply() overwrote the integrator's record of xrec */
  PetscReal   mu_record; /* mu of the record: a record is of (x, mu); another map on the filament may move mu */
  PetscInt    nmap;
  PetscReal   turn;     /* of the last adaptive evaluation: the end-to-end vector's turn summed over the legs */
  PetscBool   accuracy_set;  /* StrobeSetAccuracy() overrides the integrator's tolerances rtol0, atol0 */
  PetscReal   rtol0, atol0;
  PetscBool   fd_batch, fd_batch_set; /* -orbit_fd_batch: the two replays of a central difference as one ensemble */
  Filament    twin;     /* the second member: a copy of fil (its own work space and device step) */
  Ensemble    pair;
  PetscReal  *Rpair;    /* the two starts and the two ends, 4 n */
  /* a composed map (StrobeSetLegs): legs maps of p/legs periods, the unknowns' gauge restored between them, and
     the step record of every leg */
  PetscInt    legs;
  PetscReal  *xmid;     /* the unknowns between legs */
  PetscInt   *nrec, *caprec;
  PetscReal **hrec;
  /* the derivative: Newton's products by the tangent or by frozen differences; the tangent's path and its record */
  StrobeJacobian          jac;
  StrobeTangentPath       tpath;
  PetscReal               tmem_mb;  /* -orbit_tangent_memory: the stored path keeps every step's LU within this */
  IntegratorLinearization *lin;     /* one per leg */
  PetscReal               *linR1;   /* legs n: the end positions of every leg's linearization */
  PetscReal               *linx;    /* legs m: the unknowns at the start of every leg */
  PetscBool               lin_valid;
  PetscInt                ntan, nlin; /* tangent products (one a direction) and linearizations set up */
};

PetscErrorCode StrobeCreate(Integrator integ, Strobe *strobe)
{
  Strobe s;

  PetscFunctionBeginUser;
  PetscCall(PetscCalloc1(1, &s));
  s->integ = integ;
  PetscCall(IntegratorGetFilament(integ, &s->fil));
  s->p     = 1;
  s->legs  = 1;
  s->space = STROBE_SPACE_SHAPE; /* a fixed point is a periodic orbit of the filament, orientation included */
  s->fd_h     = 1e-5;
  s->fd_h_min = 1e-6;
  s->fd_type  = STROBE_FD_FORWARD;
  s->jac = STROBE_JACOBIAN_FD; /* the tangent is no cheaper per Newton product yet and stalls on singular families */
  s->tpath    = STROBE_TANGENT_PATH_AUTO;
  s->tmem_mb  = 8192;
  *strobe     = s;
  PetscFunctionReturn(0);
}

/* the prefix as the messages write it: "-%sfd_h" names the option the user gives */
static const char *Prefix(Strobe s)
{
  return s->prefix ? s->prefix : "";
}

static PetscErrorCode DestroyPair(Strobe s)
{
  PetscFunctionBeginUser;
  PetscCall(EnsembleDestroy(&s->pair));
  PetscCall(FilamentDestroy(&s->twin));
  PetscCall(PetscFree(s->Rpair));
  PetscFunctionReturn(0);
}

/* The per-leg step records and linearizations (of the current number of legs) */
static PetscErrorCode DestroyLegs(Strobe s)
{
  PetscFunctionBeginUser;
  for (PetscInt k = 0; k < s->legs && s->hrec; k++) PetscCall(PetscFree(s->hrec[k]));
  for (PetscInt k = 0; k < s->legs && s->lin; k++) PetscCall(IntegratorLinearizationDestroy(&s->lin[k]));
  PetscCall(PetscFree3(s->lin, s->linR1, s->linx));
  PetscCall(PetscFree3(s->nrec, s->caprec, s->hrec));
  s->lin_valid = PETSC_FALSE;
  PetscFunctionReturn(0);
}

/* Sizes and work space from the set-up filament and the space; the legs' step records; with -orbit_fd_batch the twin
   filament and the Ensemble of the two replays of a central difference (off by default: on a GPU one replay after the
   other runs the device step's resident stages, one wait a step, and beat the Ensemble's stage-by-stage transfers
   there, bench/RESULTS.md "Resident stages on the H200"). New sizes forget the record. The map's operations call it
   where the set-up is missing or out of date (after StrobeSetSpace, StrobeSetPeriods, StrobeSetLegs, StrobeSetFDBatch,
   StrobeSetFromOptions). */
PetscErrorCode StrobeSetUp(Strobe s)
{
  PetscInt n, m, N, dim;

  PetscFunctionBeginUser;
  if (s->setupcalled) PetscFunctionReturn(0);
  PetscCall(FilamentSetUp(s->fil));
  PetscCall(FilamentGetStateSize(s->fil, &n));
  PetscCall(FilamentGetBeads(s->fil, &N, &dim));
  PetscCheck(s->space == STROBE_SPACE_SHAPE || dim == 2, PETSC_COMM_SELF, PETSC_ERR_SUP,
             "-%sspace curvature is planar: use -%sspace shape with -dim 3", Prefix(s), Prefix(s));
  m = s->space == STROBE_SPACE_CURVATURE ? N - 2 : n - dim;
  if (!s->R0 || n != s->n || m != s->m) {
    PetscCall(DestroyPair(s));
    s->n = n;
    s->m = m;
    PetscCall(PetscFree7(s->R0, s->R1, s->xrec, s->xpert, s->yplus, s->yminus, s->ybase));
    PetscCall(PetscMalloc7(n, &s->R0, n, &s->R1, m, &s->xrec, m, &s->xpert, m, &s->yplus, m, &s->yminus, m, &s->ybase));
    PetscCall(PetscFree(s->xmid));
    PetscCall(PetscMalloc1(m, &s->xmid));
    s->recorded = s->lost = s->ybase_valid = s->lin_valid = PETSC_FALSE;
  }
  if (s->legs > 1 && !s->nrec) PetscCall(PetscCalloc3(s->legs, &s->nrec, s->legs, &s->caprec, s->legs, &s->hrec));
  if (!s->fd_batch_set) s->fd_batch = PETSC_FALSE;
  if (s->fd_batch) {
    IntegratorFrame frame;
    PetscCall(IntegratorGetFrame(s->integ, &frame));
    PetscCheck(frame == INTEGRATOR_FRAME_LAB, PETSC_COMM_SELF, PETSC_ERR_SUP,
               "-%sfd_batch: the ensemble of the two replays integrates in lab axes, this map in the corotating "
               "frame (-integ_frame, which is corotating by default for planar CPU runs): add -integ_frame lab or use "
               "-%sfd_batch 0",
               Prefix(s), Prefix(s));
  }
  if (s->fd_batch && !s->pair) {
    Filament two[2];
    PetscCall(FilamentDuplicate(s->fil, &s->twin));
    two[0] = s->fil;
    two[1] = s->twin;
    PetscCall(EnsembleCreate(2, two, &s->pair));
    PetscCall(EnsembleSetFromOptions(s->pair));
    PetscCall(PetscMalloc1(4 * s->n, &s->Rpair));
  } else if (!s->fd_batch) PetscCall(DestroyPair(s));
  s->setupcalled = PETSC_TRUE;
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeSetPeriods(Strobe s, PetscInt p)
{
  PetscFunctionBeginUser;
  PetscCheck(p >= 1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-p %" PetscInt_FMT ": the number of periods must be >= 1", p);
  s->p = p;
  PetscCall(StrobeSetLegs(s, 1));
  PetscFunctionReturn(0);
}

/* The map as legs maps of p/legs periods each, the unknowns' gauge restored between them (G o ... o G, G the map of
   p/legs periods): the legs-th iterate of that map, whose periodic points its period doublings and branch points
   connect to. In shape unknowns (translation removed) this is the integration over p periods up to rounding; in
   curvature unknowns every leg restarts with unstrained bonds and bond 0 along -init_angle, as the one-period map
   does, so where the orbit's bonds are strained or it turns over a period the two differ (src/cont_switch.c). After
   StrobeSetPeriods. */
PetscErrorCode StrobeSetLegs(Strobe s, PetscInt legs)
{
  PetscFunctionBeginUser;
  PetscCheck(legs >= 1 && s->p % legs == 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "StrobeSetLegs(): %" PetscInt_FMT " legs do not divide %" PetscInt_FMT " periods", legs, s->p);
  PetscCall(DestroyLegs(s));
  s->legs        = legs;
  s->recorded    = s->lost = PETSC_FALSE;
  s->setupcalled = PETSC_FALSE;
  PetscFunctionReturn(0);
}

/* Leg k of the map from positions R0 to R1: adaptive (its steps recorded) or replayed from the record. One leg
   replays the integrator's own record; several keep copies of every leg's, so that another map on the same
   integrator (the parent branch's, say) cannot replace them. */
static PetscErrorCode MapLeg(Strobe s, PetscInt k, PetscBool frozen, const PetscReal R0[], PetscReal R1[])
{
  PetscReal T, t0, t1;
  PetscInt  pl = s->p / s->legs;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetPeriod(s->fil, &T));
  t0 = k * pl * T, t1 = (k + 1) * pl * T;
  if (!frozen) {
    PetscCall(IntegratorIntegrate(s->integ, t0, t1, R0, R1));
    if (s->legs > 1) {
      PetscInt         n;
      const PetscReal *h;
      PetscReal        a, b;
      PetscCall(IntegratorGetRecord(s->integ, &a, &b, &n, &h));
      if (n > s->caprec[k]) {
        PetscCall(PetscFree(s->hrec[k]));
        PetscCall(PetscMalloc1(n, &s->hrec[k]));
        s->caprec[k] = n;
      }
      PetscCall(PetscArraycpy(s->hrec[k], h, n));
      s->nrec[k] = n;
    }
  } else if (s->legs == 1) PetscCall(IntegratorIntegrateFrozen(s->integ, R0, R1));
  else PetscCall(IntegratorIntegrateSteps(s->integ, t0, t1, s->nrec[k], s->hrec[k], R0, R1));
  PetscFunctionReturn(0);
}

/* The turn of the end-to-end vector from R0 to R1, in (-pi, pi] */
static PetscErrorCode Turn(Strobe s, const PetscReal R0[], const PetscReal R1[], PetscReal *d)
{
  PetscReal a0, a1;

  PetscFunctionBeginUser;
  PetscCall(FilamentOrientation(s->fil, R0, &a0));
  PetscCall(FilamentOrientation(s->fil, R1, &a1));
  *d = a1 - a0;
  while (*d > PETSC_PI) *d -= 2 * PETSC_PI;
  while (*d <= -PETSC_PI) *d += 2 * PETSC_PI;
  PetscFunctionReturn(0);
}

/* x -> y through all legs (R0, R1 the work positions; R1 ends as the last leg's end state) */
/* Whether the adaptive map captures its linearization: with Newton's products by the tangent (Rodas5P steps) */
static PetscErrorCode Capturing(Strobe s, PetscBool *c)
{
  char why[256];

  PetscFunctionBeginUser;
  *c = PETSC_FALSE;
  if (s->jac == STROBE_JACOBIAN_TANGENT) PetscCall(IntegratorTangentSupported(s->integ, c, why, sizeof(why)));
  PetscFunctionReturn(0);
}

/* The per-leg linearizations of the tangent's stored path, made on first use */
static PetscErrorCode LinearizationsCreate(Strobe s)
{
  PetscFunctionBeginUser;
  if (s->lin) PetscFunctionReturn(0);
  PetscCall(PetscCalloc3(s->legs, &s->lin, s->legs * s->n, &s->linR1, s->legs * s->m, &s->linx));
  for (PetscInt l = 0; l < s->legs; l++) PetscCall(IntegratorLinearizationCreate(s->integ, &s->lin[l]));
  PetscFunctionReturn(0);
}

/* x -> F^p(x). The adaptive map (not frozen) with Newton's products by the tangent captures each leg's linearization
   as it integrates (its steps' own factors: IntegratorCaptureLinearization), so the products need no replay;
   *captured says whether every leg was captured (NULL: capture nothing). */
static PetscErrorCode Map(Strobe s, PetscBool frozen, const PetscReal x[], PetscReal y[], PetscBool *captured)
{
  PetscReal      turn = 0;
  const size_t   budget = (size_t)(s->tmem_mb * 1048576.0 / s->legs);
  const PetscInt n = s->n, m = s->m;

  PetscFunctionBeginUser;
  PetscCall(IntegratorCaptureLinearization(s->integ, NULL, 0)); /* none left over from a map that failed */
  if (captured) {
    *captured = PETSC_FALSE;
    PetscCall(LinearizationsCreate(s));
  }
  PetscCall(StrobeToPositions(s, x, s->R0));
  if (captured) PetscCall(PetscArraycpy(s->linx, x, m));
  for (PetscInt k = 0; k < s->legs; k++) {
    PetscReal d;
    if (k > 0) { /* restore the gauge: positions -> unknowns -> positions */
      PetscCall(StrobeFromPositions(s, s->R1, s->xmid));
      PetscCall(StrobeToPositions(s, s->xmid, s->R0));
      if (captured) PetscCall(PetscArraycpy(&s->linx[k * m], s->xmid, m));
    }
    if (captured) PetscCall(IntegratorCaptureLinearization(s->integ, s->lin[k], budget));
    PetscCall(MapLeg(s, k, frozen, s->R0, s->R1));
    if (captured) {
      PetscBool done;
      PetscCall(IntegratorCaptureLinearization(s->integ, NULL, 0));
      PetscCall(IntegratorLinearizationGetComplete(s->lin[k], &done, &s->linR1[k * n]));
      *captured = (PetscBool)((k == 0 || *captured) && done);
    }
    if (frozen) continue; /* the turn is the adaptive map's; the derivatives' replays need none */
    PetscCall(Turn(s, s->R0, s->R1, &d));
    turn += d;
  }
  if (!frozen) s->turn = turn;
  PetscCall(StrobeFromPositions(s, s->R1, y));
  PetscFunctionReturn(0);
}

/* The default before the options: orbitcont's correctors work next to bifurcations, where D F - I is nearly
   singular and the O(h) error of a forward difference spoils the Newton step (test cont_pd_run: the step across
   the period doubling is refused), so they take central differences. */
PetscErrorCode StrobeSetFDType(Strobe s, StrobeFDType type)
{
  PetscFunctionBeginUser;
  s->fd_type = type;
  PetscFunctionReturn(0);
}

/* Central differences as one ensemble of the two sides (see StrobeDerivativeStep); before StrobeSetFromOptions: the
   default */
PetscErrorCode StrobeSetFDBatch(Strobe s, PetscBool batch)
{
  PetscFunctionBeginUser;
  s->fd_batch     = batch;
  s->fd_batch_set = PETSC_TRUE;
  s->setupcalled  = PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeSetSpace(Strobe s, StrobeSpace space)
{
  PetscFunctionBeginUser;
  s->space       = space;
  s->recorded    = s->lost = PETSC_FALSE;
  s->setupcalled = PETSC_FALSE;
  PetscFunctionReturn(0);
}

/* The prefix of the Strobe's options, as KSPSetOptionsPrefix: StrobeSetFromOptions reads -<prefix>space,
   -<prefix>fd_h, ... The programs' Strobes take "orbit_" (ProgramMapCreate); NULL or "" clears it. */
PetscErrorCode StrobeSetOptionsPrefix(Strobe s, const char prefix[])
{
  PetscFunctionBeginUser;
  PetscCheck(!prefix || prefix[0] != '-', PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
             "StrobeSetOptionsPrefix(%s): the prefix must not begin with a hyphen", prefix);
  PetscCall(PetscFree(s->prefix));
  if (prefix && prefix[0]) PetscCall(PetscStrallocpy(prefix, &s->prefix));
  PetscFunctionReturn(0);
}

/* prefix appended to the one set (the whole prefix if none is) */
PetscErrorCode StrobeAppendOptionsPrefix(Strobe s, const char prefix[])
{
  char *old = s->prefix, *cat;
  size_t la, lb;

  PetscFunctionBeginUser;
  if (!prefix || !prefix[0]) PetscFunctionReturn(0);
  if (!old) {
    PetscCall(StrobeSetOptionsPrefix(s, prefix));
    PetscFunctionReturn(0);
  }
  PetscCheck(prefix[0] != '-', PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
             "StrobeAppendOptionsPrefix(%s): the prefix must not begin with a hyphen", prefix);
  PetscCall(PetscStrlen(old, &la));
  PetscCall(PetscStrlen(prefix, &lb));
  PetscCall(PetscMalloc1(la + lb + 1, &cat));
  PetscCall(PetscStrcpy(cat, old));
  PetscCall(PetscStrcat(cat, prefix));
  PetscCall(PetscFree(old));
  s->prefix = cat;
  PetscFunctionReturn(0);
}

/* NULL where none is set; the string is the Strobe's */
PetscErrorCode StrobeGetOptionsPrefix(Strobe s, const char *prefix[])
{
  PetscFunctionBeginUser;
  *prefix = s->prefix;
  PetscFunctionReturn(0);
}

/* Reads the options under the Strobe's prefix (StrobeSetOptionsPrefix); the messages and the help texts name them
   with it. */
PetscErrorCode StrobeSetFromOptions(Strobe s)
{
  const char *P        = Prefix(s);
  PetscBool   hmin_set = PETSC_FALSE, tangent_ok, legs_set;
  PetscInt    legs = s->legs;
  char        hmin_help[256], fdtype_help[512], why[256];

  PetscFunctionBeginUser;
  PetscCall(PetscSNPrintf(hmin_help, sizeof(hmin_help),
                          "Smallest relative step the products are refined to where GMRES fails on them or Newton "
                          "stalls, in (0, -%sfd_h] (= -%sfd_h: never refine)",
                          P, P));
  PetscCall(PetscSNPrintf(fdtype_help, sizeof(fdtype_help),
                          "Differences of Newton's products D F^p v: with -%sjacobian fd, of the map (forward: one "
                          "frozen replay each; central: two); with tangent, in its second-derivative term (forward: "
                          "1e-10..5e-7 relative; central: 1e-10..3e-7, one more pass over the pairs a step)",
                          P));
  PetscOptionsBegin(PETSC_COMM_SELF, s->prefix, "Stroboscopic map", "Strobe");
  PetscCall(OFOptionsEnum("-space",
                          "Unknowns of the map: shape (positions relative to bead 0: periodic orbits of the filament) "
                          "or curvature (kappa: the paper's map, which resets the orientation every map)",
                          "StrobeSetSpace", StrobeSpaces, (PetscEnum)s->space, (PetscEnum *)&s->space, NULL));
  PetscCall(OFOptionsReal("-fd_h", "Relative step of the finite differences D F^p v (frozen steps), in (0, 0.1]", "",
                          s->fd_h, &s->fd_h, NULL));
  PetscCall(OFOptionsReal("-fd_h_min", hmin_help, "StrobeRefineDerivativeStep", s->fd_h_min, &s->fd_h_min, &hmin_set));
  PetscCall(IntegratorTangentSupported(s->integ, &tangent_ok, why, sizeof(why)));
  {
    PetscCall(OFOptionsEnum("-jacobian",
                            "Newton's products D F^p v: fd (frozen finite differences of the map) or tangent (the "
                            "map's own derivative, Rodas5P steps: quadratic Newton, no step to refine at strongly "
                            "unstable orbits; stalls on a singular family such as the straight rods in shape unknowns)",
                            "StrobeSetJacobian", StrobeJacobians, (PetscEnum)s->jac, (PetscEnum *)&s->jac, NULL));
  }
  PetscCall(OFOptionsEnum(
      "-tangent_path",
      "How the tangent is applied: stored (kept LU factors and analytic Jacobian products, for a few directions), "
      "matrix (exact stage Jacobians and BLAS3, for blocks) or auto (stored below 8 directions)",
      "StrobeTangent", StrobeTangentPaths, (PetscEnum)s->tpath, (PetscEnum *)&s->tpath, NULL));
  PetscCall(OFOptionsReal(
      "-tangent_memory", "MB the stored tangent may keep for its LU factors (beyond: refactored at every product), > 0",
      "StrobeTangent", s->tmem_mb, &s->tmem_mb, NULL));
  PetscCall(OFOptionsEnum("-fd_type", fdtype_help, "StrobeSetFDType", StrobeFDTypes, (PetscEnum)s->fd_type,
                          (PetscEnum *)&s->fd_type, NULL));
  {
    PetscBool batch = s->fd_batch_set ? s->fd_batch : PETSC_FALSE, set;
    PetscCall(PetscOptionsBool("-fd_batch",
                               "Run the two replays of a central difference as one ensemble (one batched velocity "
                               "launch and overlapping LUs on the GPU, stage by stage)",
                               "StrobeSetFDBatch", batch, &batch, &set));
    if (set) PetscCall(StrobeSetFDBatch(s, batch));
  }
  {
    PetscCall(OFOptionsInt("-legs",
                           "The map as this many maps of p/legs periods, the unknowns' gauge restored between them "
                           "(must divide -p; 2 for the period-2p orbits of orbitcont's period-doubling branches)",
                           "StrobeSetLegs", legs, &legs, &legs_set));
  }
  PetscOptionsEnd();
  /* checked after the block, so that an error leaves nothing of it allocated */
  PetscCheck(s->jac == STROBE_JACOBIAN_FD || tangent_ok, PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
             "-%sjacobian tangent: %s", P, why);
  if (legs_set) {
    PetscCheck(legs >= 1 && s->p % legs == 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
               "-%slegs %" PetscInt_FMT ": must be >= 1 and divide the period %" PetscInt_FMT, P, legs, s->p);
    PetscCall(StrobeSetLegs(s, legs));
  }
  PetscCheck(s->tmem_mb > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-%stangent_memory %g: must be > 0 (MB)", P,
             (double)s->tmem_mb);
  PetscCheck(s->fd_h > 0 && s->fd_h <= 0.1, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-%sfd_h %g: must be in (0, 0.1]", P, (double)s->fd_h);
  /* the default floor above a smaller -fd_h: no refinement */
  if (!hmin_set) s->fd_h_min = PetscMin(s->fd_h_min, s->fd_h);
  PetscCheck(s->fd_h_min > 0 && s->fd_h_min <= s->fd_h, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "-%sfd_h_min %g: must be in (0, -%sfd_h = %g]", P, (double)s->fd_h_min, P, (double)s->fd_h);
  s->fd_h0       = s->fd_h;
  s->fd_type0    = s->fd_type;
  s->setupcalled = PETSC_FALSE; /* the space or -fd_batch may have changed */
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeView(Strobe s, PetscViewer v)
{
  PetscFunctionBeginUser;
  PetscCall(StrobeSetUp(s));
  PetscCall(
      PetscViewerASCIIPrintf(v, "Map: F^%" PetscInt_FMT " (%" PetscInt_FMT " leg%s), %s unknowns (%" PetscInt_FMT "), ",
                             s->p, s->legs, s->legs == 1 ? "" : "s", StrobeSpaces[s->space], s->m));
  if (s->jac == STROBE_JACOBIAN_TANGENT)
    PetscCall(PetscViewerASCIIPrintf(v, "Newton's products by the tangent (%s path, %g MB)",
                                     StrobeTangentPaths[s->tpath], (double)s->tmem_mb));
  else
    PetscCall(PetscViewerASCIIPrintf(v, "Newton's products by %s frozen differences, step %g",
                                     StrobeFDTypes[s->fd_type], (double)s->fd_h));
  PetscCall(PetscViewerASCIIPrintf(v, "%s\n", s->fd_batch ? ", central differences as one ensemble" : ""));
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeDestroy(Strobe *strobe)
{
  Strobe s = *strobe;

  PetscFunctionBeginUser;
  if (!s) PetscFunctionReturn(0);
  PetscCall(PetscFree7(s->R0, s->R1, s->xrec, s->xpert, s->yplus, s->yminus, s->ybase));
  PetscCall(PetscFree(s->xmid));
  PetscCall(DestroyLegs(s));
  PetscCall(DestroyPair(s));
  PetscCall(PetscFree(s->prefix));
  PetscCall(PetscFree(s));
  *strobe = NULL;
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeGetSize(Strobe s, PetscInt *m)
{
  PetscFunctionBeginUser;
  PetscCall(StrobeSetUp(s));
  *m = s->m;
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeGetPeriods(Strobe s, PetscInt *p)
{
  PetscFunctionBeginUser;
  *p = s->p;
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeGetLegs(Strobe s, PetscInt *legs)
{
  PetscFunctionBeginUser;
  *legs = s->legs;
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeGetSpace(Strobe s, StrobeSpace *space)
{
  PetscFunctionBeginUser;
  *space = s->space;
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeGetIntegrator(Strobe s, Integrator *in)
{
  PetscFunctionBeginUser;
  *in = s->integ;
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeGetDerivativeStep(Strobe s, PetscReal *h)
{
  PetscFunctionBeginUser;
  *h = s->fd_h;
  PetscFunctionReturn(0);
}

/* GMRES failed on the products at the current step, or Newton stalled on them: make it 10x smaller, and central, down
   to -orbit_fd_h_min. Next to strongly unstable orbits the map is so nonlinear across a relative step of 1e-5 that
   products along different directions are inconsistent with one linear operator, and GMRES's own residual falls while
   the true one stalls (N = 64, sigma 0.75, the period-2 orbit at 4.19e5 past its fold, |m| up to 8.3;
   bench/fd_step_scan.sh: GMRES's residual 1e-11..5e-10, the true one 23 % with forward differences at 1e-5; central 0.4
   % at 1e-5, 0.02 % at 1e-6 and 0.1 % at 1e-7, where rounding takes over). *refined is false at the floor. Products are
   bitwise those of the coarser step until a solver calls this. */
PetscErrorCode StrobeRefineDerivativeStep(Strobe s, PetscBool *refined)
{
  PetscFunctionBeginUser;
  *refined = (PetscBool)(s->jac == STROBE_JACOBIAN_FD &&
                         s->fd_h / 10 >= s->fd_h_min * (1 - 1e-12)); /* the tangent has no step */
  if (!*refined) PetscFunctionReturn(0);
  s->fd_h /= 10;
  s->fd_type = STROBE_FD_CENTRAL;
  PetscFunctionReturn(0);
}

/* Back to the options' step and type (a continuation's new branch) */
PetscErrorCode StrobeResetDerivativeStep(Strobe s)
{
  PetscFunctionBeginUser;
  if (s->fd_h0 > 0) {
    s->fd_h    = s->fd_h0;
    s->fd_type = s->fd_type0;
  }
  PetscFunctionReturn(0);
}

/* Tangent products so far (one a direction) and stored linearizations set up (one replay with an LU a step each) */
PetscErrorCode StrobeGetTangentCounts(Strobe s, PetscInt *nprod, PetscInt *nlin)
{
  PetscFunctionBeginUser;
  if (nprod) *nprod = s->ntan;
  if (nlin) *nlin = s->nlin;
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeGetEvaluations(Strobe s, PetscInt *nmap)
{
  PetscFunctionBeginUser;
  *nmap = s->nmap;
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeToPositions(Strobe s, const PetscReal x[], PetscReal R[])
{
  PetscInt dim;

  PetscFunctionBeginUser;
  PetscCall(StrobeSetUp(s));
  PetscCall(FilamentGetBeads(s->fil, NULL, &dim));
  if (s->space == STROBE_SPACE_CURVATURE) PetscCall(FilamentFromCurvature(s->fil, x, R));
  else {
    for (PetscInt c = 0; c < dim; c++) R[c] = 0;
    PetscCall(PetscArraycpy(&R[dim], x, s->m));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeFromPositions(Strobe s, const PetscReal R[], PetscReal x[])
{
  PetscInt dim;

  PetscFunctionBeginUser;
  PetscCall(StrobeSetUp(s));
  PetscCall(FilamentGetBeads(s->fil, NULL, &dim));
  if (s->space == STROBE_SPACE_CURVATURE) PetscCall(FilamentCurvature(s->fil, R, x));
  else
    for (PetscInt k = 0; k < s->m; k++) x[k] = R[dim + k] - R[k % dim];
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeApply(Strobe s, const PetscReal x[], PetscReal y[])
{
  PetscBool capture, captured = PETSC_FALSE;

  PetscFunctionBeginUser;
  PetscCall(StrobeSetUp(s));
  s->lin_valid = PETSC_FALSE;
  PetscCall(Capturing(s, &capture));
  PetscCall(Map(s, PETSC_FALSE, x, y, capture ? &captured : NULL));
  PetscCall(PetscArraycpy(s->xrec, x, s->m));
  PetscCall(FilamentGetMu(s->fil, &s->mu_record));
  s->recorded   = PETSC_TRUE;
  s->lost       = PETSC_FALSE;
  s->ybase_valid = PETSC_FALSE;
  s->lin_valid  = captured;
  s->nmap++;
  PetscFunctionReturn(0);
}

/* StrobeApply() for a solver's trial point: an integration that fails there (a non-finite state, a bond strain over
   -integ_max_strain, a step size collapse) is returned as *ok = false and its message in why[] instead of an error,
   so that a Newton line search or a continuation step can back off. Errors of any other kind (memory, a bad
   argument) still stop the run. */
PetscErrorCode StrobeTryApply(Strobe s, const PetscReal x[], PetscReal y[], PetscBool *ok, char why[], size_t len)
{
  PetscErrorCode ierr;

  PetscFunctionBeginUser;
  PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, NULL));
  ierr = StrobeApply(s, x, y);
  PetscCall(PetscPopErrorHandler());
  *ok = (PetscBool)!ierr;
  if (ierr) {
    const char *text;
    char       *specific;
    PetscCall(PetscErrorMessage(ierr, &text, &specific));
    PetscCheck(ierr == PETSC_ERR_NOT_CONVERGED || ierr == PETSC_ERR_FP || ierr == PETSC_ERR_MAT_LU_ZRPVT,
               PETSC_COMM_SELF, ierr,
               "the map failed at a trial point with an error that is not an integration failure: %s",
               specific ? specific : text);
    PetscCall(PetscStrncpy(why, specific ? specific : text, len));
    if (s->recorded) s->lost = PETSC_TRUE; /* the integrator's steps are the failed map's now, xrec's are gone */
  }
  PetscFunctionReturn(0);
}

/* The turn of the end-to-end vector over the last adaptive evaluation (StrobeApply), summed over the legs, in
   radians. In shape unknowns a fixed point returns unturned (the orientation is among the unknowns); in curvature
   unknowns every map restarts along -init_angle, so a fixed point can return turned: it is then a fixed point of that
   map but not a periodic orbit of the filament, whose orientation drifts (docs/limits.md; src/stability.c). */
PetscErrorCode StrobeGetTurn(Strobe s, PetscReal *turn)
{
  PetscFunctionBeginUser;
  *turn = s->turn;
  PetscFunctionReturn(0);
}

/* Positions at the end of the last map evaluation (StrobeApply or StrobeApplyFrozen), lab frame. */
PetscErrorCode StrobeGetEndPositions(Strobe s, const PetscReal **R1)
{
  PetscFunctionBeginUser;
  PetscCall(StrobeSetUp(s));
  *R1 = s->R1;
  PetscFunctionReturn(0);
}

/* The derivatives replay the steps recorded at xrec. A failed trial map (StrobeTryApply) has overwritten them, while
   the solver may still ask for products at xrec (SNES's local-minimum check after a failed line search multiplies by
   the Jacobian of the last good iterate): they are recorded there again first, at the record's mu. */
static PetscErrorCode RestoreRecord(Strobe s)
{
  const PetscReal turn = s->turn;
  PetscReal       mu;
  PetscBool       capture;

  PetscFunctionBeginUser;
  if (!s->lost) PetscFunctionReturn(0);
  PetscCall(FilamentGetMu(s->fil, &mu));
  if (mu != s->mu_record) PetscCall(FilamentSetMu(s->fil, s->mu_record));
  PetscCall(Capturing(s, &capture));
  PetscCall(Map(s, PETSC_FALSE, s->xrec, s->yplus, capture ? &s->lin_valid : NULL));
  if (mu != s->mu_record) PetscCall(FilamentSetMu(s->fil, mu));
  s->turn = turn; /* the turn is the last StrobeApply()'s */
  s->lost = PETSC_FALSE;
  s->nmap++;
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeApplyFrozen(Strobe s, const PetscReal x[], PetscReal y[])
{
  PetscFunctionBeginUser;
  PetscCheck(s->recorded, PETSC_COMM_SELF, PETSC_ERR_ORDER,
             "StrobeApplyFrozen() needs a step record: call StrobeApply() first");
  PetscCall(RestoreRecord(s));
  PetscCall(Map(s, PETSC_TRUE, x, y, NULL));
  s->nmap++;
  PetscFunctionReturn(0);
}

/* The record's steps replayed at the parameter mu, the map's own mu unchanged: a frozen difference in mu (a
   continuation's dF/dlambda) */
PetscErrorCode StrobeApplyFrozenAt(Strobe s, const PetscReal x[], PetscReal mu, PetscReal y[])
{
  PetscReal mu_map;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetMu(s->fil, &mu_map));
  PetscCheck(s->recorded, PETSC_COMM_SELF, PETSC_ERR_ORDER,
             "StrobeApplyFrozenAt() needs a step record: call StrobeApply() first");
  PetscCall(RestoreRecord(s));
  PetscCall(FilamentSetMu(s->fil, mu));
  PetscCall(Map(s, PETSC_TRUE, x, y, NULL));
  PetscCall(FilamentSetMu(s->fil, mu_map));
  s->nmap++;
  PetscFunctionReturn(0);
}

/* The map's parameter: the filament's mu (shared by every map on it). The record keeps the mu it was made at:
   StrobeRecordAt() records again where mu moved, and a lost record is made again at its own mu, while products and
   replays run at the map's mu (after a failed trial map at another mu, SNES multiplies by the Jacobian of its last
   good iterate). */
PetscErrorCode StrobeSetMu(Strobe s, PetscReal mu)
{
  PetscReal now;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetMu(s->fil, &now));
  if (mu == now) PetscFunctionReturn(0);
  PetscCall(FilamentSetMu(s->fil, mu));
  if (s->twin) PetscCall(FilamentSetMu(s->twin, mu));
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeGetMu(Strobe s, PetscReal *mu)
{
  PetscFunctionBeginUser;
  PetscCall(FilamentGetMu(s->fil, mu));
  PetscFunctionReturn(0);
}

/* The tolerances the map integrates at (its integrator's): a solver's looser stages, a tighter check. PETSC_DEFAULT
   for both: back to those of the integrator's options. Frozen replays of a record do not depend on them. */
PetscErrorCode StrobeSetAccuracy(Strobe s, PetscReal rtol, PetscReal atol)
{
  PetscReal r, a;

  PetscFunctionBeginUser;
  if (!s->accuracy_set) PetscCall(IntegratorGetTolerances(s->integ, &s->rtol0, &s->atol0));
  s->accuracy_set = (PetscBool)(rtol != (PetscReal)PETSC_DEFAULT || atol != (PetscReal)PETSC_DEFAULT);
  if (rtol == (PetscReal)PETSC_DEFAULT) rtol = s->rtol0;
  if (atol == (PetscReal)PETSC_DEFAULT) atol = s->atol0;
  PetscCall(IntegratorGetTolerances(s->integ, &r, &a));
  if (r != rtol || a != atol) PetscCall(IntegratorSetTolerances(s->integ, rtol, atol));
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeGetAccuracy(Strobe s, PetscReal *rtol, PetscReal *atol)
{
  PetscFunctionBeginUser;
  PetscCall(IntegratorGetTolerances(s->integ, rtol, atol));
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeRecordAt(Strobe s, const PetscReal x[])
{
  PetscBool same;
  PetscReal mu;

  PetscFunctionBeginUser;
  PetscCall(StrobeSetUp(s));
  PetscCall(FilamentGetMu(s->fil, &mu));
  same = (PetscBool)(s->recorded && !s->lost && s->mu_record == mu);
  for (PetscInt k = 0; same && k < s->m; k++) same = (PetscBool)(s->xrec[k] == x[k]);
  if (!same) PetscCall(StrobeApply(s, x, s->yplus));
  PetscFunctionReturn(0);
}

/* Both sides of a central difference (starts Rpair[0, 2n), ends Rpair[2n, 4n)) as one ensemble of two, through every
   leg with that leg's frozen steps and the gauge restored between legs as in Map(): bitwise the two replays, with one
   batched velocity launch per stage on the GPU. */
static PetscErrorCode PairMap(Strobe s)
{
  const PetscInt  n = s->n, pl = s->p / s->legs;
  PetscReal       T, t0, t1;
  PetscInt        ns;
  const PetscReal *h;
  IntegratorStats a, b;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetPeriod(s->fil, &T));
  PetscCall(EnsembleGetStats(s->pair, &a));
  for (PetscInt k = 0; k < s->legs; k++) {
    if (k > 0)
      for (PetscInt j = 0; j < 2; j++) {
        PetscCall(StrobeFromPositions(s, s->Rpair + (2 + j) * n, s->xmid));
        PetscCall(StrobeToPositions(s, s->xmid, s->Rpair + j * n));
      }
    if (s->legs == 1) PetscCall(IntegratorGetRecord(s->integ, &t0, &t1, &ns, &h));
    else t0 = k * pl * T, t1 = (k + 1) * pl * T, ns = s->nrec[k], h = s->hrec[k];
    PetscCall(EnsembleIntegrateSteps(s->pair, t0, t1, ns, h, s->Rpair, s->Rpair + 2 * n));
  }
  PetscCall(EnsembleGetStats(s->pair, &b));
  b.steps   = 2 * (b.steps - a.steps); /* counted per filament, as two replays would be */
  b.rejects = 0;
  b.rhs     = 2 * (b.rhs - a.rhs);
  b.jac     = 2 * (b.jac - a.jac);
  b.solves  = 2 * (b.solves - a.solves);
  b.runs    = 2 * (b.runs - a.runs);
  PetscCall(IntegratorAddStats(s->integ, &b));
  PetscFunctionReturn(0);
}

/* The step of a difference along v is relative: h (1 + |x|_inf)/|v|_inf in absolute terms, so the perturbation is a
   fixed fraction of the state whatever the scale of v; 0 for v = 0. */
static PetscReal DifferenceStep(Strobe s, const PetscReal v[], PetscReal h)
{
  PetscReal vmax = 0, xmax = 0;

  for (PetscInt k = 0; k < s->m; k++) {
    vmax = PetscMax(vmax, PetscAbsReal(v[k]));
    xmax = PetscMax(xmax, PetscAbsReal(s->xrec[k]));
  }
  return vmax == 0 ? 0 : h * (1 + xmax) / vmax;
}

PetscErrorCode StrobeDerivativeStep(Strobe s, const PetscReal v[], PetscReal h, PetscReal dy[])
{
  PetscReal eps;

  PetscFunctionBeginUser;
  PetscCall(StrobeSetUp(s));
  eps = DifferenceStep(s, v, h);
  if (eps == 0) {
    PetscCall(PetscArrayzero(dy, s->m));
    PetscFunctionReturn(0);
  }
  if (s->fd_batch) {
    const PetscInt n = s->n;
    PetscReal      mu, mu_twin;
    PetscCheck(s->recorded, PETSC_COMM_SELF, PETSC_ERR_ORDER,
               "StrobeDerivativeStep() needs a step record: call StrobeApply() first");
    PetscCall(RestoreRecord(s));
    PetscCall(FilamentGetMu(s->fil, &mu));
    PetscCall(FilamentGetMu(s->twin, &mu_twin));
    if (mu_twin != mu) PetscCall(FilamentSetMu(s->twin, mu)); /* another map on fil moved mu */
    for (PetscInt k = 0; k < s->m; k++) s->xpert[k] = s->xrec[k] + eps * v[k];
    PetscCall(StrobeToPositions(s, s->xpert, s->Rpair));
    for (PetscInt k = 0; k < s->m; k++) s->xpert[k] = s->xrec[k] - eps * v[k];
    PetscCall(StrobeToPositions(s, s->xpert, s->Rpair + n));
    PetscCall(PairMap(s));
    PetscCall(StrobeFromPositions(s, s->Rpair + 2 * n, s->yplus));
    PetscCall(StrobeFromPositions(s, s->Rpair + 3 * n, s->yminus));
    PetscCall(PetscArraycpy(s->R1, s->Rpair + 3 * n, n)); /* the end of the last evaluation, as for two replays */
    s->nmap += 2;
  } else {
    for (PetscInt k = 0; k < s->m; k++) s->xpert[k] = s->xrec[k] + eps * v[k];
    PetscCall(StrobeApplyFrozen(s, s->xpert, s->yplus));
    for (PetscInt k = 0; k < s->m; k++) s->xpert[k] = s->xrec[k] - eps * v[k];
    PetscCall(StrobeApplyFrozen(s, s->xpert, s->yminus));
  }
  for (PetscInt k = 0; k < s->m; k++) dy[k] = (s->yplus[k] - s->yminus[k]) / (2 * eps);
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeDerivative(Strobe s, const PetscReal v[], PetscReal dy[])
{
  PetscReal eps;

  PetscFunctionBeginUser;
  PetscCall(StrobeSetUp(s));
  if (s->jac == STROBE_JACOBIAN_TANGENT) { /* the difference type inside the tangent follows -orbit_fd_type */
    if (s->fd_type == STROBE_FD_CENTRAL) PetscCall(StrobeTangent(s, 1, v, dy));
    else PetscCall(StrobeTangentNewton(s, v, dy));
    PetscFunctionReturn(0);
  }
  if (s->fd_type == STROBE_FD_CENTRAL) {
    PetscCall(StrobeDerivativeStep(s, v, s->fd_h, dy));
    PetscFunctionReturn(0);
  }
  eps = DifferenceStep(s, v, s->fd_h);
  if (eps == 0) {
    PetscCall(PetscArrayzero(dy, s->m));
    PetscFunctionReturn(0);
  }
  /* the base value is the frozen replay at the record (not the recorded run's own result), so the difference is
     of one smooth map whatever the TS type; it is replayed once per record, at the record's mu */
  if (!s->ybase_valid) {
    PetscReal mu;
    PetscCall(FilamentGetMu(s->fil, &mu));
    PetscCheck(mu == s->mu_record, PETSC_COMM_SELF, PETSC_ERR_ORDER,
               "StrobeDerivative() at mu %g, but the steps were recorded at mu %g", (double)mu, (double)s->mu_record);
    PetscCall(StrobeApplyFrozen(s, s->xrec, s->ybase));
    s->ybase_valid = PETSC_TRUE;
  }
  for (PetscInt k = 0; k < s->m; k++) s->xpert[k] = s->xrec[k] + eps * v[k];
  PetscCall(StrobeApplyFrozen(s, s->xpert, s->yplus));
  for (PetscInt k = 0; k < s->m; k++) dy[k] = (s->yplus[k] - s->ybase[k]) / eps;
  PetscFunctionReturn(0);
}

/* Tangents of StrobeToPositions at x: dR (n x k) from dx (m x k), column-major. Curvature: bead 0 fixed, bond i along
   phi_i = init_angle + sum_{j<i} 2 atan(a kappa_j/2), so dR_{i+1} = dR_i + a (-sin phi_i, cos phi_i) dphi_i. */
static PetscErrorCode ToPositionsTangent(Strobe s, const PetscReal x[], PetscInt k, const PetscReal dx[],
                                         PetscReal dR[])
{
  const PetscInt n = s->n, m = s->m;
  PetscInt       N, dim;
  PetscReal      a, angle;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetBeads(s->fil, &N, &dim));
  PetscCall(FilamentGetGeometry(s->fil, &a, NULL));
  PetscCall(FilamentGetInitAngle(s->fil, &angle));
  for (PetscInt j = 0; j < k; j++) {
    const PetscReal *v = &dx[j * m];
    PetscReal       *w = &dR[j * n];
    if (s->space == STROBE_SPACE_SHAPE) {
      for (PetscInt c = 0; c < dim; c++) w[c] = 0;
      PetscCall(PetscArraycpy(&w[dim], v, m));
    } else {
      PetscReal phi = angle, dphi = 0;
      w[0] = w[1] = 0;
      for (PetscInt i = 0; i < N - 1; i++) {
        if (i > 0) {
          const PetscReal z = a * x[i - 1] / 2;
          phi += 2 * PetscAtanReal(z);
          dphi += a / (1 + z * z) * v[i - 1];
        }
        w[2 * (i + 1)]     = w[2 * i] - a * PetscSinReal(phi) * dphi;
        w[2 * (i + 1) + 1] = w[2 * i + 1] + a * PetscCosReal(phi) * dphi;
      }
    }
  }
  PetscFunctionReturn(0);
}

/* Tangents of StrobeFromPositions at R. Curvature (planar): kappa_i = (2/a) tan(theta_i/2), theta_i = atan2(p x q,
   p . q) for the bonds p, q at bead i, so dkappa_i = (1/a) (1 + tan^2(theta_i/2)) (dot dcz - cz ddot)/(cz^2 + dot^2).
 */
static PetscErrorCode FromPositionsTangent(Strobe s, const PetscReal R[], PetscInt k, const PetscReal dR[],
                                           PetscReal dx[])
{
  const PetscInt n = s->n, m = s->m;
  PetscInt       N, dim;
  PetscReal      a;

  PetscFunctionBeginUser;
  PetscCall(FilamentGetBeads(s->fil, &N, &dim));
  PetscCall(FilamentGetGeometry(s->fil, &a, NULL));
  for (PetscInt j = 0; j < k; j++) {
    const PetscReal *w = &dR[j * n];
    PetscReal       *v = &dx[j * m];
    if (s->space == STROBE_SPACE_SHAPE) {
      for (PetscInt c = 0; c < m; c++) v[c] = w[dim + c] - w[c % dim];
    } else {
      for (PetscInt i = 1; i < N - 1; i++) {
        const PetscReal px = R[2 * i] - R[2 * i - 2], py = R[2 * i + 1] - R[2 * i - 1];
        const PetscReal qx = R[2 * i + 2] - R[2 * i], qy = R[2 * i + 3] - R[2 * i + 1];
        const PetscReal dpx = w[2 * i] - w[2 * i - 2], dpy = w[2 * i + 1] - w[2 * i - 1];
        const PetscReal dqx = w[2 * i + 2] - w[2 * i], dqy = w[2 * i + 3] - w[2 * i + 1];
        const PetscReal cz = px * qy - py * qx, dot = px * qx + py * qy;
        const PetscReal dcz  = dpx * qy + px * dqy - dpy * qx - py * dqx,
                        ddot = dpx * qx + px * dqx + dpy * qy + py * dqy;
        const PetscReal th = PetscAtan2Real(cz, dot), tn = PetscTanReal(th / 2);
        v[i - 1] = (1 + tn * tn) / a * (dot * dcz - cz * ddot) / (cz * cz + dot * dot);
      }
    }
  }
  PetscFunctionReturn(0);
}

/* The stored linearization of every leg at the record (IntegratorLinearizationSetUp), built at the first product
   after a record: one replay with a Jacobian and an LU a step, then kept until the next StrobeApply(). */
static PetscErrorCode LinearizeRecord(Strobe s)
{
  const PetscInt n = s->n, m = s->m, pl = s->p / s->legs;
  const size_t   budget = (size_t)(s->tmem_mb * 1048576.0 / s->legs);
  PetscReal      T;

  PetscFunctionBeginUser;
  if (s->lin_valid) PetscFunctionReturn(0);
  PetscCall(RestoreRecord(s)); /* a lost record is made again, and captured where Capturing() */
  if (s->lin_valid) PetscFunctionReturn(0);
  PetscCall(FilamentGetPeriod(s->fil, &T));
  PetscCall(LinearizationsCreate(s));
  PetscCall(PetscArraycpy(s->linx, s->xrec, m));
  for (PetscInt l = 0; l < s->legs; l++) {
    PetscReal        t0, t1;
    PetscInt         ns;
    const PetscReal *h;
    if (l > 0) PetscCall(StrobeFromPositions(s, &s->linR1[(l - 1) * n], &s->linx[l * m])); /* the gauge, as in Map() */
    PetscCall(StrobeToPositions(s, &s->linx[l * m], s->R0));
    if (s->legs == 1) PetscCall(IntegratorGetRecord(s->integ, &t0, &t1, &ns, &h));
    else t0 = l * pl * T, t1 = (l + 1) * pl * T, ns = s->nrec[l], h = s->hrec[l];
    PetscCall(IntegratorLinearizationSetUp(s->lin[l], t0, ns, h, s->R0, budget, &s->linR1[l * n]));
  }
  s->lin_valid = PETSC_TRUE;
  s->nlin++;
  PetscFunctionReturn(0);
}

/* D F^p applied to k directions V (m x k, column-major) at the record: the tangent of the frozen replay through every
   leg. Few directions go through the stored linearization (IntegratorLinearizationApply: analytic Jacobian products
   and kept factors), blocks through the exact stage Jacobians (IntegratorTangentSteps: BLAS3); -orbit_tangent_path. */
static PetscErrorCode Tangent(Strobe s, IntegratorDifference dif, PetscInt k, const PetscReal V[], PetscReal DY[])
{
  const PetscInt    n = s->n, m = s->m, pl = s->p / s->legs;
  StrobeTangentPath path = s->tpath;
  PetscReal        *dR0, *dR1, *dxm, T, mu;

  PetscFunctionBeginUser;
  PetscCheck(s->recorded, PETSC_COMM_SELF, PETSC_ERR_ORDER,
             "StrobeTangent() needs a step record: call StrobeApply() first");
  PetscCall(FilamentGetMu(s->fil, &mu));
  PetscCheck(mu == s->mu_record, PETSC_COMM_SELF, PETSC_ERR_ORDER,
             "StrobeTangent() at mu %g, but the steps were recorded at mu %g", (double)mu, (double)s->mu_record);
  if (path == STROBE_TANGENT_PATH_AUTO)
    path = k < STROBE_TANGENT_BLOCK ? STROBE_TANGENT_PATH_STORED : STROBE_TANGENT_PATH_MATRIX;
  s->ntan += k;
  PetscCall(PetscMalloc3(n * k, &dR0, n * k, &dR1, m * k, &dxm));
  if (path == STROBE_TANGENT_PATH_STORED) {
    PetscCall(LinearizeRecord(s));
    PetscCall(ToPositionsTangent(s, s->linx, k, V, dR0));
    for (PetscInt l = 0; l < s->legs; l++) {
      if (l > 0) {
        PetscCall(FromPositionsTangent(s, &s->linR1[(l - 1) * n], k, dR1, dxm));
        PetscCall(ToPositionsTangent(s, &s->linx[l * m], k, dxm, dR0));
      }
      PetscCall(IntegratorLinearizationApply(s->lin[l], dif, k, dR0, dR1));
    }
    PetscCall(FromPositionsTangent(s, &s->linR1[(s->legs - 1) * n], k, dR1, DY));
    PetscCall(PetscFree3(dR0, dR1, dxm));
    PetscFunctionReturn(0);
  }
  PetscCall(RestoreRecord(s));
  PetscCall(FilamentGetPeriod(s->fil, &T));
  PetscCall(StrobeToPositions(s, s->xrec, s->R0));
  PetscCall(ToPositionsTangent(s, s->xrec, k, V, dR0));
  for (PetscInt l = 0; l < s->legs; l++) {
    PetscReal        t0, t1;
    PetscInt         ns;
    const PetscReal *h;
    if (l > 0) { /* the gauge restored between legs, as in Map() */
      PetscCall(StrobeFromPositions(s, s->R1, s->xmid));
      PetscCall(FromPositionsTangent(s, s->R1, k, dR1, dxm));
      PetscCall(StrobeToPositions(s, s->xmid, s->R0));
      PetscCall(ToPositionsTangent(s, s->xmid, k, dxm, dR0));
    }
    if (s->legs == 1) PetscCall(IntegratorGetRecord(s->integ, &t0, &t1, &ns, &h));
    else t0 = l * pl * T, t1 = (l + 1) * pl * T, ns = s->nrec[l], h = s->hrec[l];
    PetscCall(IntegratorTangentSteps(s->integ, t0, t1, ns, h, s->R0, k, dR0, s->R1, dR1));
  }
  PetscCall(FromPositionsTangent(s, s->R1, k, dR1, DY));
  PetscCall(PetscFree3(dR0, dR1, dxm));
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeTangent(Strobe s, PetscInt k, const PetscReal V[], PetscReal DY[])
{
  PetscFunctionBeginUser;
  PetscCall(Tangent(s, INTEGRATOR_DIFFERENCE_CENTRAL, k, V, DY));
  PetscFunctionReturn(0);
}

/* Newton's product by the tangent: the stored path with a forward difference in its second-derivative term (one
   pass over the bead pairs a step fewer than StrobeTangent's central one; 1e-10 to 5e-7 relative, against 1e-3 for
   the frozen forward difference of the whole map) */
PetscErrorCode StrobeTangentNewton(Strobe s, const PetscReal v[], PetscReal dy[])
{
  PetscFunctionBeginUser;
  PetscCall(Tangent(s, INTEGRATOR_DIFFERENCE_FORWARD, 1, v, dy));
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeSetTangentPath(Strobe s, StrobeTangentPath path)
{
  PetscFunctionBeginUser;
  s->tpath = path;
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeSetJacobian(Strobe s, StrobeJacobian jac)
{
  PetscFunctionBeginUser;
  s->jac = jac;
  PetscFunctionReturn(0);
}

PetscErrorCode StrobeGetJacobian(Strobe s, StrobeJacobian *jac)
{
  PetscFunctionBeginUser;
  *jac = s->jac;
  PetscFunctionReturn(0);
}

/* States after 0..p periods (lab frame), net rotation of the end-to-end vector (unwrapped) and net displacement
   of the centroid over the p periods. */
PetscErrorCode StrobeOrbitStates(Strobe s, const PetscReal x[], PetscReal Rk[], PetscReal *rotation, PetscReal disp[3])
{
  PetscInt  n, N, dim;
  PetscReal T, rot = 0;

  PetscFunctionBeginUser;
  PetscCall(StrobeSetUp(s));
  PetscCall(FilamentGetBeads(s->fil, &N, &dim));
  n = s->n;
  PetscCall(FilamentGetPeriod(s->fil, &T));
  PetscCall(StrobeToPositions(s, x, Rk));
  for (PetscInt k = 1; k <= s->p; k++) {
    PetscReal d;
    if (k > 1 && (k - 1) % (s->p / s->legs) == 0) { /* a composed map restores the gauge between its legs */
      PetscCall(StrobeFromPositions(s, &Rk[(k - 1) * n], s->xmid));
      PetscCall(StrobeToPositions(s, s->xmid, &Rk[(k - 1) * n]));
    }
    PetscCall(IntegratorIntegrate(s->integ, (k - 1) * T, k * T, &Rk[(k - 1) * n], &Rk[k * n]));
    PetscCall(Turn(s, &Rk[(k - 1) * n], &Rk[k * n], &d));
    rot += d;
  }
  s->recorded = s->lost = PETSC_FALSE; /* the per-period integrations replaced the record */
  *rotation   = rot;
  for (PetscInt c = 0; c < 3; c++) disp[c] = 0;
  for (PetscInt i = 0; i < N; i++)
    for (PetscInt c = 0; c < dim; c++) disp[c] += (Rk[s->p * n + i * dim + c] - Rk[i * dim + c]) / N;
  PetscFunctionReturn(0);
}

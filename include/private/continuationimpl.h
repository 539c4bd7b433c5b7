/* The Continuation object's data and the internal interface between its sources: continuation.c (the object's
   lifecycle and the branch driver), cont_corrector.c (the bordered Newton corrector, the tangent and the evaluation of
   a point), cont_detect.c (detection and location of special points, and joins with branches computed already),
   cont_switch.c (branch switching at branch points and period doublings) and cont_io.c (branch file output, restart
   and -cont_known files). */
#pragma once
#include <continuation.h>
#include <newton.h>

#define CONT_MAX_BRANCH 8

typedef struct {
  Strobe    strobe;
  Stability stab;
  PetscInt  p;
  PetscInt  half; /* period-2p branch (its strobe created here): the slot of the period-p branch it doubles; -1: none */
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
  /* the corrector: Newton (SNES prefix -cont_) on y = (x, lambda), with the border row and dF/dlambda added here */
  Newton     newton;
  Vec        Y, G, Z, E, Xm;
  PetscReal *ypred, *border, *dfdlambda, *ylin, *tmp, *tmp2; /* dfdlambda: dF/dlambda at ylin */
  PetscBool  lin_valid;
  PetscReal  glam;          /* the border residual at the last evaluated point */
  char       refusal[1200]; /* why Correct() refused its point */
  /* branch starts still to be run */
  Start    starts[CONT_MAX_BRANCH];
  PetscInt nstarts, nrun;
  /* results */
  ContinuationPoint *pts;
  PetscReal         *pts_x, *pts_tangent, *pts_vector; /* per point: x (m), tangent (m + 1), critical vector (m) */
  PetscInt           npts, cap;
  char               out[PETSC_MAX_PATH_LEN + 64];
  PetscBool          out_fallback; /* a write of out failed: out is now the fallback file that took the branch */
  /* branches known from earlier runs (-cont_known): per point file, branch, period, legs, lambda, and x (m) */
  PetscInt   nknown;
  PetscReal *known_pts, *known_x;
  char       known_files[CONT_MAX_BRANCH][PETSC_MAX_PATH_LEN];
  PetscInt   nknown_files;
};

/* The weighted inner product a.W b, W = diag(1/m, ..., 1/m, 1), on vectors of m + 1 */
static inline PetscReal WDot(Continuation c, const PetscReal a[], const PetscReal b[])
{
  PetscReal s = 0;
  for (PetscInt k = 0; k < c->m; k++) s += a[k] * b[k];
  return s / c->m + a[c->m] * b[c->m];
}

/* The map of the branch being computed */
static inline Strobe CurStrobe(Continuation c)
{
  return c->br[c->cur].strobe;
}

/* The corrector's Newton, on the map of the branch being computed */
static inline PetscErrorCode ContGetNewton(Continuation c, Newton *newton)
{
  *newton = c->newton;
  return NewtonSetStrobe(c->newton, CurStrobe(c));
}

/* cont_corrector.c: the corrector's Newton created, its arrays and the Newton's set-up; lambda into the filament; the
   linearisation at y; the corrector from y0 + s d with border b; the unit tangent; the turn of a restart point; a
   point's measures */
PETSC_INTERN PetscErrorCode ContCorrectorCreate(Continuation);
PETSC_INTERN PetscErrorCode ContCorrectorSetUp(Continuation);
PETSC_INTERN PetscErrorCode ContSetLambda(Continuation, PetscReal lam);
PETSC_INTERN PetscErrorCode ContLinearize(Continuation, const PetscReal y[]);
PETSC_INTERN PetscErrorCode ContCorrect(Continuation, const PetscReal y0[], const PetscReal d[], PetscReal s,
                                        const PetscReal b[], PetscReal maxcorr, PetscReal y[], PetscInt *its,
                                        PetscBool *ok);
PETSC_INTERN PetscErrorCode ContTangent(Continuation, const PetscReal y[], const PetscReal b[], PetscReal t[],
                                        PetscBool *ok);
PETSC_INTERN PetscErrorCode ContMeasureTurn(Continuation, const PetscReal y[], PetscReal *turn);
PETSC_INTERN PetscErrorCode ContEvaluate(Continuation, const PetscReal y[], ContinuationPoint *pt);

/* cont_detect.c: location of a special point of the given type between two points, and whether a point runs along a
   branch computed already */
PETSC_INTERN PetscErrorCode ContLocate(Continuation, ContinuationPointType type, const PetscReal y0[],
                                       const PetscReal t0[], const ContinuationPoint *p0, PetscReal s1,
                                       const ContinuationPoint *p1, const PetscReal t1[], const PetscReal d[],
                                       const PetscReal b[]);
PETSC_INTERN PetscErrorCode ContJoinsBranch(Continuation, const PetscReal y[], const PetscReal t[], PetscInt period,
                                            PetscInt legs, PetscBool run, PetscInt *seg, PetscInt *file);

/* cont_switch.c: the start queued off a located BP or PD, the period-2p slot, the fixed-point defect on another slot's
   map, and the first point of a switched branch */
PETSC_INTERN PetscErrorCode ContQueueSwitch(Continuation, ContinuationPointType type, const PetscReal y[],
                                            const PetscReal t[], const PetscReal v[]);
PETSC_INTERN PetscErrorCode ContAddDoubledBranch(Continuation, Start *st);
PETSC_INTERN PetscErrorCode ContFixedPointDefect(Continuation, PetscInt slot, const PetscReal y[], PetscReal *defect);
PETSC_INTERN PetscErrorCode ContSwitchFirstStep(Continuation, Start *st, PetscReal y[], PetscReal t[], PetscReal yn[],
                                                PetscReal d[], PetscReal b[], PetscReal *ds, ContinuationPoint *p0,
                                                PetscBool *ok);

/* cont_io.c: a point appended to the results (and to the output file), and the -cont_known files read */
PETSC_INTERN PetscErrorCode ContAppendPoint(Continuation, const ContinuationPoint *pt, const PetscReal y[],
                                            const PetscReal t[], const PetscReal v[]);
PETSC_INTERN PetscErrorCode ContReadKnown(Continuation);

/* continuation.c: a branch slot's stability solver, and a branch start queued */
PETSC_INTERN PetscErrorCode ContBranchSetUp(Continuation, Branch *b);
PETSC_INTERN PetscErrorCode ContPushStart(Continuation, PetscInt branch, PetscInt parent, const PetscReal y[],
                                          const PetscReal t[], PetscReal ds, PetscInt dir, ContinuationPointType from,
                                          Start **st);

/* Phase: classification of a stroboscopic run into the dynamical phases of Agrawal & Mitra (Sec. III A, Fig. 2
   and 3): straight, periodic buckling, two-period, complex, complex transient (plus multi-period, unsettled and
   failed), from the curvature at every snapshot (strobe per period) and, for swimming, the centroid and the
   direction of bond 0. Thresholds are options (prefix -phase_); docs/options.md ("Phase classification") and
   phase.c say why. It owns only its thresholds; PhaseClassify reads the caller's arrays. Lifecycle: PhaseCreate, the
   setters, PhaseSetFromOptions (-phase_*), PhaseClassify, PhaseView, PhaseDestroy. */
#pragma once
#include <petscsys.h>
#include <io.h>

typedef enum {
  PHASE_STRAIGHT,
  PHASE_PERIODIC_BUCKLING,
  PHASE_TWO_PERIOD,
  PHASE_COMPLEX,
  PHASE_COMPLEX_TRANSIENT,
  PHASE_MULTI_PERIOD, /* repeats with a period 3..-phase_max_period (default 4) */
  PHASE_UNSETTLED,    /* a simple shape still growing, decaying or drifting: run more periods */
  PHASE_FAILED        /* the integration failed; set by the caller, never by PhaseClassify() */
} PhaseType;
PETSC_EXTERN const char *const PhaseTypes[];

#define PHASE_MAX_PERIOD_LIMIT 8

typedef struct {
  PhaseType phase;
  PetscInt  period;          /* smallest p <= max_period with stroboscopic return error <= repeat_tol; 0: none */
  PetscInt  periods, window; /* periods classified, late-window length (periods) */
  PetscReal amplitude;       /* mean over the window of |kappa|_2 = (int kappa^2 ds)^(1/2) at phase 0, 1/L */
  PetscReal amplitude_max;   /* its maximum over the window */
  PetscReal ret[PHASE_MAX_PERIOD_LIMIT]; /* ret[p-1]: max over the window of |kappa(t) - kappa(t - pT)| / (largest
                                            |kappa| of the period ending at t), phase 0 */
  PetscReal between;         /* the same for p = period (or 1) over every sampled phase of the period */
  PetscReal mirror; /* max over the window of |kappa(t) + kappa(t - T)| / (the same scale as ret), phase 0 (0: mirror
                       2-cycle) */
  PetscInt  complex_periods; /* periods whose normalised shape changed by more than shape_tol (whole run) */
  PetscInt  complex_window;  /* of those, in the window */
  PetscReal displacement;    /* centroid displacement per period, |c(n) - c(n - q)|/q, q a multiple of the period */
  PetscReal rotation;        /* rotation of bond 0 per period over the same q periods, radians (angle[] unwrapped) */
  PetscBool swimming;        /* displacement or |rotation| above swim_tol (never for straight or unsettled) */
} PhaseResult;

typedef struct _p_Phase *Phase;

PETSC_EXTERN PetscErrorCode PhaseCreate(MPI_Comm, Phase *);
PETSC_EXTERN PetscErrorCode PhaseSetFromOptions(Phase);
PETSC_EXTERN PetscErrorCode PhaseDestroy(Phase *);
PETSC_EXTERN PetscErrorCode PhaseView(Phase, PetscViewer);
PETSC_EXTERN PetscErrorCode PhaseSetTolerances(Phase, PetscReal straight, PetscReal repeat, PetscReal between,
                                               PetscReal shape, PetscReal swim);
PETSC_EXTERN PetscErrorCode PhaseGetTolerances(Phase, PetscReal *straight, PetscReal *repeat, PetscReal *between,
                                               PetscReal *shape, PetscReal *swim);
PETSC_EXTERN PetscErrorCode PhaseSetTransient(Phase, PetscInt periods);
PETSC_EXTERN PetscErrorCode PhaseSetMaxPeriod(Phase, PetscInt p);
PETSC_EXTERN PetscErrorCode PhaseSetWindow(Phase, PetscInt periods); /* 0: automatic, max(4, periods/4) */

/* periods n >= 2 (max_period is clipped to n - 1) and strobe m >= 1 snapshots per period: kappa is (n m + 1) x ncurv
   (snapshot 0 the start, phase 0 at every m-th), centroid (n m + 1) x 3 and angle (n m + 1, the direction of bond 0,
   continuous: unwrapped) may both be NULL (then no swimming report). */
PETSC_EXTERN PetscErrorCode PhaseClassify(Phase, PetscInt n, PetscInt m, PetscInt ncurv, const PetscReal kappa[],
                                          const PetscReal centroid[], const PetscReal angle[], PhaseResult *);
PETSC_EXTERN PetscErrorCode PhaseWriteAttributes(Phase, IOFile, const char *group);       /* the thresholds */
PETSC_EXTERN PetscErrorCode PhaseResultWrite(const PhaseResult *, IOFile, const char *group); /* the result */

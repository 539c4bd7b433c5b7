/* Continuation: branches of periodic orbits followed in lambda = log(mu), pseudo-arclength (default) or natural
   parameter, with the Floquet multipliers of every point, detection and location of folds, branch points, period
   doublings and Neimark-Sacker points, and switching onto the branches that emanate there. Options -cont_*.
   It owns the corrector (a Newton, newton.h), the maps and stability solvers of its branches and the points found.
   Lifecycle: ContinuationCreate, ContinuationSetFromOptions (-cont_*, and the corrector's SNES), ContinuationSetUp
   (the corrector's arrays, the first branch's stability solver, the -cont_known files), ContinuationSetStart or
   ContinuationSetStartFromFile, ContinuationRun, ContinuationView, ContinuationDestroy. */
#pragma once
#include <orbit.h>
#include <stability.h>

typedef enum { CONT_ARCLENGTH, CONT_NATURAL } ContinuationType;
typedef enum {
  CONT_POINT_REGULAR,
  CONT_POINT_START,
  CONT_POINT_END,
  CONT_POINT_FOLD,
  CONT_POINT_BP,
  CONT_POINT_PD,
  CONT_POINT_NS
} ContinuationPointType;
PETSC_EXTERN const char *const ContinuationTypes[];
PETSC_EXTERN const char *const ContinuationPointTypes[];

#define CONT_MAX_MULT 16 /* multipliers kept per point (the leading ones by modulus) */

typedef struct {
  PetscInt              branch, period, newton;
  ContinuationPointType type;
  PetscReal             mu, kappa_rms, kappa_max, residual, ds,
      test;       /* ds: the step to take from here; test: the located test function */
  PetscReal turn; /* end-to-end turn over the map at the orbit (rad, StrobeGetTurn; NaN: a file without it) */
  PetscInt              nmult, unstable;
  PetscInt legs; /* the map of the point's branch: its period applied in legs parts (StrobeSetLegs; 2 on a branch from a
                    period doubling) */
  PetscReal             mult[2 * CONT_MAX_MULT]; /* (re, im) pairs, decreasing modulus */
} ContinuationPoint;

typedef struct _p_Continuation *Continuation;

PETSC_EXTERN PetscErrorCode ContinuationCreate(Strobe, Continuation *);
PETSC_EXTERN PetscErrorCode ContinuationSetFromOptions(Continuation);
PETSC_EXTERN PetscErrorCode ContinuationSetUp(Continuation);
PETSC_EXTERN PetscErrorCode ContinuationSetOutput(Continuation,
                                                  const char *path); /* rewritten (temp + rename) after every point */
/* the file the branch went to: the output, or the fallback file that took it when a write failed (*fallback) */
PETSC_EXTERN PetscErrorCode ContinuationGetOutput(Continuation, const char **path, PetscBool *fallback);
PETSC_EXTERN PetscErrorCode ContinuationSetStart(Continuation, const PetscReal x[], PetscReal mu);
PETSC_EXTERN PetscErrorCode ContinuationSetStartFromFile(Continuation, const char *spec); /* branch.h5:<point> */
PETSC_EXTERN PetscErrorCode ContinuationRun(Continuation);
/* has[type] for type FOLD..NS: the special points between two neighbouring points p0, p1 (NULL: folds only) */
PETSC_EXTERN PetscErrorCode ContinuationCrossings(const ContinuationPoint *p0, const ContinuationPoint *p1,
                                                  PetscBool fold, PetscBool has[]);
PETSC_EXTERN PetscErrorCode ContinuationStepResolved(const ContinuationPoint *p0, const ContinuationPoint *p1,
                                                     PetscBool *one); /* at most one change of stability between them */
PETSC_EXTERN PetscErrorCode ContinuationTestFunction(const ContinuationPoint *p0, const ContinuationPoint *p1,
                                                     const ContinuationPoint *pt, ContinuationPointType type,
                                                     PetscReal *g, PetscInt *idx);
PETSC_EXTERN PetscErrorCode ContinuationGetLostCount(Continuation,
                                                     PetscInt *n); /* branches that ended before their limits */
PETSC_EXTERN PetscErrorCode ContinuationView(Continuation, PetscViewer);
PETSC_EXTERN PetscErrorCode ContinuationWrite(Continuation, IOFile);
PETSC_EXTERN PetscErrorCode ContinuationDestroy(Continuation *);
/* the corrector's SNES (its KSP serves the tangent solves too) and the points in the output so far */
PETSC_EXTERN PetscErrorCode ContinuationGetSNES(Continuation, SNES *);
PETSC_EXTERN PetscErrorCode ContinuationGetPointCount(Continuation, PetscInt *);

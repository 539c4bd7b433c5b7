/* Strobe: the stroboscopic map F^p over p forcing periods, in one of two sets of unknowns:
   curvature (kappa, N-2 values; bead 0 at the origin, bond 0 along -init_angle, bond lengths a) or
   shape (positions of beads 1..N-1 relative to bead 0). Its derivative is a finite difference of the map with the
   step sequence frozen at the base point, a smooth function of the input: central (StrobeDerivativeStep, the
   Floquet multipliers) or, for Newton's products, forward or central as -orbit_fd_type says (StrobeDerivative).
   Owns: its work space, the step record of the last adaptive evaluation (per leg), the tangent's linearizations,
   its options prefix and, with -orbit_fd_batch, a twin filament and the Ensemble of a central difference's two
   replays. Borrows the Integrator and its Filament (their creator destroys them after the Strobe); the map's
   parameter mu and its tolerances are set through it (StrobeSetMu, StrobeSetAccuracy).
   Options prefix: as a PETSc object's, set by its creator (StrobeSetOptionsPrefix / StrobeAppendOptionsPrefix,
   before StrobeSetFromOptions); StrobeSetFromOptions reads -<prefix>space, -<prefix>fd_h, ... and its messages name
   the options with the prefix. Every creator in the repository (ProgramMapCreate, the continuation's doubled
   branches, which take their parent's, the tests and benches) sets "orbit_", so the option names in this file and
   in docs/options.md are the -orbit_* ones; without a prefix they are -space, -fd_h, ...
   Lifecycle: StrobeCreate, StrobeSetOptionsPrefix, the setters (StrobeSetPeriods, ...), StrobeSetFromOptions (read
   only), StrobeSetUp (allocates; the operations call it where a setter left it out of date), the operations,
   StrobeView, StrobeDestroy. */
#pragma once
#include <integrator.h>

typedef enum { STROBE_SPACE_CURVATURE, STROBE_SPACE_SHAPE } StrobeSpace;
PETSC_EXTERN const char *const StrobeSpaces[];
typedef enum { STROBE_FD_FORWARD, STROBE_FD_CENTRAL } StrobeFDType; /* Newton's products (-orbit_fd_type) */
PETSC_EXTERN const char *const StrobeFDTypes[];

typedef enum { STROBE_JACOBIAN_TANGENT, STROBE_JACOBIAN_FD } StrobeJacobian; /* Newton's products (-orbit_jacobian) */
PETSC_EXTERN const char *const StrobeJacobians[];
typedef enum { STROBE_TANGENT_PATH_AUTO, STROBE_TANGENT_PATH_MATRIX, STROBE_TANGENT_PATH_STORED } StrobeTangentPath;
PETSC_EXTERN const char *const StrobeTangentPaths[];

typedef struct _p_Strobe *Strobe;

PETSC_EXTERN PetscErrorCode StrobeCreate(Integrator, Strobe *);
PETSC_EXTERN PetscErrorCode StrobeSetOptionsPrefix(Strobe, const char prefix[]); /* NULL or "": none */
PETSC_EXTERN PetscErrorCode StrobeAppendOptionsPrefix(Strobe, const char prefix[]);
PETSC_EXTERN PetscErrorCode StrobeGetOptionsPrefix(Strobe, const char *prefix[]); /* NULL: none */
PETSC_EXTERN PetscErrorCode StrobeSetPeriods(Strobe, PetscInt p);
PETSC_EXTERN PetscErrorCode
StrobeSetLegs(Strobe, PetscInt legs); /* composed map: legs maps of p/legs periods, the gauge restored between */
PETSC_EXTERN PetscErrorCode StrobeSetSpace(Strobe, StrobeSpace);
PETSC_EXTERN PetscErrorCode StrobeSetFDType(Strobe, StrobeFDType); /* before StrobeSetFromOptions: the default */
PETSC_EXTERN PetscErrorCode StrobeSetFDBatch(Strobe, PetscBool); /* central differences as one ensemble of both sides */
PETSC_EXTERN PetscErrorCode StrobeSetJacobian(Strobe, StrobeJacobian); /* before StrobeSetFromOptions: the default */
PETSC_EXTERN PetscErrorCode StrobeGetJacobian(Strobe, StrobeJacobian *);
PETSC_EXTERN PetscErrorCode StrobeSetTangentPath(Strobe, StrobeTangentPath);
PETSC_EXTERN PetscErrorCode StrobeSetFromOptions(Strobe); /* under its prefix: -orbit_space, -orbit_fd_h, ... */
PETSC_EXTERN PetscErrorCode StrobeSetUp(Strobe);
PETSC_EXTERN PetscErrorCode StrobeSetMu(Strobe, PetscReal mu); /* the map's parameter (the filament's mu) */
PETSC_EXTERN PetscErrorCode StrobeGetMu(Strobe, PetscReal *mu);
PETSC_EXTERN PetscErrorCode StrobeSetAccuracy(Strobe, PetscReal rtol, PetscReal atol); /* PETSC_DEFAULT: the options' */
PETSC_EXTERN PetscErrorCode StrobeGetAccuracy(Strobe, PetscReal *rtol, PetscReal *atol);
PETSC_EXTERN PetscErrorCode StrobeView(Strobe, PetscViewer); /* one line: periods, legs, unknowns, the derivative */
PETSC_EXTERN PetscErrorCode StrobeDestroy(Strobe *);
PETSC_EXTERN PetscErrorCode StrobeGetSize(Strobe, PetscInt *m);
PETSC_EXTERN PetscErrorCode StrobeGetPeriods(Strobe, PetscInt *p);
PETSC_EXTERN PetscErrorCode StrobeGetLegs(Strobe, PetscInt *legs);
PETSC_EXTERN PetscErrorCode StrobeGetSpace(Strobe, StrobeSpace *);
PETSC_EXTERN PetscErrorCode StrobeGetIntegrator(Strobe, Integrator *);
PETSC_EXTERN PetscErrorCode StrobeGetEvaluations(Strobe, PetscInt *nmap);
PETSC_EXTERN PetscErrorCode StrobeGetTangentCounts(Strobe, PetscInt *nprod, PetscInt *nlin);
PETSC_EXTERN PetscErrorCode StrobeGetDerivativeStep(Strobe, PetscReal *h);
PETSC_EXTERN PetscErrorCode StrobeRefineDerivativeStep(
    Strobe, PetscBool *refined); /* GMRES failed or Newton stalled: step / 10, central, to -orbit_fd_h_min */
PETSC_EXTERN PetscErrorCode StrobeResetDerivativeStep(Strobe); /* back to the options' step and type */

PETSC_EXTERN PetscErrorCode StrobeToPositions(Strobe, const PetscReal x[], PetscReal R[]);
PETSC_EXTERN PetscErrorCode StrobeFromPositions(Strobe, const PetscReal R[], PetscReal x[]);
PETSC_EXTERN PetscErrorCode StrobeApply(Strobe, const PetscReal x[], PetscReal y[]); /* adaptive steps, recorded */
PETSC_EXTERN PetscErrorCode StrobeTryApply(Strobe, const PetscReal x[], PetscReal y[], PetscBool *ok, char why[],
                                           size_t len); /* integration failure: *ok false, why */
PETSC_EXTERN PetscErrorCode StrobeApplyFrozen(Strobe, const PetscReal x[], PetscReal y[]); /* replays the last record */
PETSC_EXTERN PetscErrorCode StrobeApplyFrozenAt(Strobe, const PetscReal x[], PetscReal mu, PetscReal y[]); /* at mu */
PETSC_EXTERN PetscErrorCode StrobeGetEndPositions(Strobe, const PetscReal **R1); /* end state of the last evaluation */
PETSC_EXTERN PetscErrorCode StrobeGetTurn(Strobe,
                                          PetscReal *turn); /* end-to-end turn over the last StrobeApply (rad) */
PETSC_EXTERN PetscErrorCode StrobeRecordAt(Strobe, const PetscReal x[]); /* record steps at x unless done */
PETSC_EXTERN PetscErrorCode StrobeDerivative(
    Strobe, const PetscReal v[], PetscReal dy[]); /* Newton's D F^p v at the recorded point (-orbit_jacobian) */
PETSC_EXTERN PetscErrorCode StrobeTangent(Strobe, PetscInt k, const PetscReal V[],
                                          PetscReal DY[]); /* D F^p V, V m x k */
PETSC_EXTERN PetscErrorCode StrobeTangentNewton(Strobe, const PetscReal v[],
                                                PetscReal dy[]); /* cheaper, less accurate */
PETSC_EXTERN PetscErrorCode StrobeDerivativeStep(Strobe, const PetscReal v[], PetscReal h,
                                                 PetscReal dy[]); /* central, relative step h */
PETSC_EXTERN PetscErrorCode StrobeOrbitStates(Strobe, const PetscReal x[], PetscReal Rk[], PetscReal *rotation,
                                              PetscReal disp[3]);

/* Stability: Floquet multipliers of an orbit, the eigenvalues of D F^p at the orbit in the orbit's unknowns,
   with SLEPc EPS on a MatShell (largest magnitude first; options -stab_eps_*) or, for small problems, from the
   dense monodromy matrix and LAPACK (-stab_dense). A report per orbit: stable or not, nearest +1 and -1.
   It owns the EPS, the monodromy's shell and the multipliers of the last solve. Lifecycle: StabilityCreate (the EPS
   with its defaults), StabilitySetFromOptions (-stab_*, -stab_eps_*), StabilitySetUp (the shell; called by
   StabilitySolve if the program does not), StabilitySolve, StabilityView / StabilityWrite, StabilityDestroy. */
#pragma once
#include <slepceps.h>
#include <strobe.h>
#include <io.h>

typedef struct _p_Stability *Stability;

/* a curvature-space orbit that turns more than this over its map (rad) is not a periodic orbit of the filament
   (StrobeGetTurn): the straight orbit returns unturned to ~1e-9, buckled orbits 1e-4 to 3e-2 (bench/RESULTS.md) */
#define STAB_TURN_TOL 1e-6

PETSC_EXTERN PetscErrorCode StabilityCreate(Strobe, Stability *);
PETSC_EXTERN PetscErrorCode StabilitySetFromOptions(Stability);
PETSC_EXTERN PetscErrorCode StabilitySetUp(Stability);
PETSC_EXTERN PetscErrorCode StabilitySolve(Stability, Vec x);
PETSC_EXTERN PetscErrorCode StabilityGetMultipliers(Stability, PetscInt *k, const PetscReal **re, const PetscReal **im,
                                                    const PetscReal **err);
PETSC_EXTERN PetscErrorCode StabilityGetVector(Stability, PetscInt i, const PetscReal **v);
PETSC_EXTERN PetscErrorCode StabilityGetUnstableCount(Stability, PetscInt *);
PETSC_EXTERN PetscErrorCode StabilityView(Stability, PetscViewer);
PETSC_EXTERN PetscErrorCode StabilityWrite(Stability, IOFile);
PETSC_EXTERN PetscErrorCode StabilityDestroy(Stability *);

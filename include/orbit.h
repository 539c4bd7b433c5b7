/* Orbit: a periodic orbit of the stroboscopic map, N_p(x) = F^p(x) - x = 0, solved by the Newton layer (newton.h:
   Jacobian-free Newton-Krylov, unprefixed SNES options) in stages of map accuracy, with initial guesses
   (evolve:n, file:, mode:k), deflation of known orbits and a per-orbit report.
   It owns its Newton, the solution and the p + 1 states of the orbit found. Lifecycle: OrbitCreate,
   OrbitSetFromOptions (-orbit_*, and the SNES's), OrbitSetUp (arrays, the Newton's set-up, the -orbit_deflate files;
   called by the functions that need it if the program does not), OrbitSolve, OrbitView / OrbitWrite, OrbitDestroy. */
#pragma once
#include <petscsnes.h>
#include <strobe.h>
#include <io.h>

typedef struct _p_Orbit *Orbit;

typedef struct {
  PetscBool           converged;
  SNESConvergedReason reason;
  PetscInt            newton, gmres, maps, minimal_period;
  PetscInt            tangents, linearizations; /* tangent products and the linearizations they used */
  PetscInt            fd_refinements; /* times GMRES failed or Newton stalled and the products' step was refined
                                         (StrobeRefineDerivativeStep) */
  PetscReal           residual, xnorm, rotation, displacement[3], wall;
  PetscReal map_error; /* |F(x) at rtol/100 - F(x)|, an estimate of the map's error at the orbit (< 0: not computed) */
  PetscReal           kappa_max, energy_bend, strain_max;
} OrbitInfo;

PETSC_EXTERN PetscErrorCode OrbitCreate(Strobe, Orbit *);
PETSC_EXTERN PetscErrorCode OrbitSetOptionsPrefix(Orbit, const char prefix[]); /* default "orbit_" */
PETSC_EXTERN PetscErrorCode OrbitSetFromOptions(Orbit);
PETSC_EXTERN PetscErrorCode OrbitSetUp(Orbit);
PETSC_EXTERN PetscErrorCode OrbitSetGuess(Orbit, const PetscReal x[]);
PETSC_EXTERN PetscErrorCode OrbitSetGuessFromString(Orbit, const char *spec);
PETSC_EXTERN PetscErrorCode OrbitAddDeflation(Orbit, const PetscReal x[]);
PETSC_EXTERN PetscErrorCode OrbitAddDeflationRadius(Orbit, const PetscReal x[], PetscReal radius);
PETSC_EXTERN PetscErrorCode OrbitSolve(Orbit);
PETSC_EXTERN PetscErrorCode OrbitGetInfo(Orbit, OrbitInfo *);
PETSC_EXTERN PetscErrorCode OrbitGetSolution(Orbit, Vec *);
PETSC_EXTERN PetscErrorCode OrbitGetStates(Orbit, const PetscReal **Rk); /* (p + 1) x n positions, after OrbitSolve */
PETSC_EXTERN PetscErrorCode OrbitGetSNES(Orbit, SNES *);
PETSC_EXTERN PetscErrorCode OrbitView(Orbit, PetscViewer);
PETSC_EXTERN PetscErrorCode OrbitWrite(Orbit, IOFile);
PETSC_EXTERN PetscErrorCode OrbitDestroy(Orbit *);

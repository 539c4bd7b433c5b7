/* Parts of the Integrator shared with the Ensemble (src/ensemble.c). */
#pragma once
#include <integrator.h>

/* a I + b J of the autonomous filament system at x = (R, tau) into the column-major P (order and leading dimension
   N dim + 1): the matrix of an implicit step, exactly as the Integrator's IJacobian assembles it on the CPU. */
PETSC_INTERN PetscErrorCode IntegratorStepMatrix(Filament, const PetscReal x[], PetscReal a, PetscReal b, PetscReal P[]);

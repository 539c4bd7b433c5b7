/* The programs' map: a Filament, its Integrator and the Strobe over them, each created, read from the options and set
   up in that order (orbitfind, orbitcont). The struct owns the three; ProgramMapDestroy destroys them in reverse. */
#pragma once
#include <strobe.h>

typedef struct {
  Filament   fil;
  Integrator in;
  Strobe     strobe;
} ProgramMap;

/* p: the map's periods; fd_type: the default of -orbit_fd_type (NULL: the Strobe's own) */
PETSC_EXTERN PetscErrorCode ProgramMapCreate(PetscInt p, const StrobeFDType *fd_type, ProgramMap *);
PETSC_EXTERN PetscErrorCode ProgramMapDestroy(ProgramMap *);

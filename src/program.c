/* The programs' chain Filament -> Integrator -> Strobe (include/private/program.h) */
#include <private/program.h>

PetscErrorCode ProgramMapCreate(PetscInt p, const StrobeFDType *fd_type, ProgramMap *map)
{
  PetscFunctionBeginUser;
  PetscCall(FilamentCreate(PETSC_COMM_SELF, &map->fil));
  PetscCall(FilamentSetFromOptions(map->fil));
  PetscCall(FilamentSetUp(map->fil));
  PetscCall(IntegratorCreate(map->fil, &map->in));
  PetscCall(IntegratorSetFromOptions(map->in));
  PetscCall(IntegratorSetUp(map->in));
  PetscCall(StrobeCreate(map->in, &map->strobe));
  PetscCall(StrobeSetOptionsPrefix(map->strobe, "orbit_")); /* the programs' map options are -orbit_* */
  if (fd_type) PetscCall(StrobeSetFDType(map->strobe, *fd_type));
  PetscCall(StrobeSetPeriods(map->strobe, p));
  PetscCall(StrobeSetFromOptions(map->strobe));
  PetscCall(StrobeSetUp(map->strobe));
  PetscFunctionReturn(0);
}

PetscErrorCode ProgramMapDestroy(ProgramMap *map)
{
  PetscFunctionBeginUser;
  PetscCall(StrobeDestroy(&map->strobe));
  PetscCall(IntegratorDestroy(&map->in));
  PetscCall(FilamentDestroy(&map->fil));
  PetscFunctionReturn(0);
}

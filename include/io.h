/* io: HDF5 files through PETSc's HDF5 viewer. Every file is written under a temporary name and renamed
   when complete; datasets are tables (rows x columns [x dim]) written one row per viewer time step.
   Schema (README "Output"): /trajectory, /orbit, /floquet groups with the model parameters as attributes. */
#pragma once
#include <petscviewerhdf5.h>
#include <filament.h>

typedef struct _p_IOFile *IOFile;

PETSC_EXTERN PetscErrorCode IOFileCreate(const char *path, PetscBool overwrite, IOFile *);
PETSC_EXTERN PetscErrorCode IOFileCommit(IOFile *);  /* close and rename onto the final name */
PETSC_EXTERN PetscErrorCode IOFileDiscard(IOFile *); /* close and remove the temporary file */

PETSC_EXTERN PetscErrorCode IOWriteTable(IOFile, const char *group, const char *name, PetscInt rows, PetscInt cols, PetscInt bs, const PetscReal data[]);
PETSC_EXTERN PetscErrorCode IOWriteAttributeReal(IOFile, const char *obj, const char *name, PetscReal);
PETSC_EXTERN PetscErrorCode IOWriteAttributeInt(IOFile, const char *obj, const char *name, PetscInt);
PETSC_EXTERN PetscErrorCode IOWriteAttributeString(IOFile, const char *obj, const char *name, const char *);
PETSC_EXTERN PetscErrorCode IOWriteFilament(IOFile, const char *group, Filament);

/* Reading: "path[:k]" selects row k (negative counts from the end) of the positions of /orbit or /trajectory. */
PETSC_EXTERN PetscErrorCode IOReadTable(const char *path, const char *group, const char *name, PetscInt *rows, PetscInt *cols, PetscReal **data);
PETSC_EXTERN PetscErrorCode IOReadState(Filament, const char *spec, PetscReal R[], PetscReal *t, char group[], size_t glen);
PETSC_EXTERN PetscErrorCode IOReadAttributeReal(const char *path, const char *obj, const char *name, PetscReal *);

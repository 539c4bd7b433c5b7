/* Private layout of Filament, for the implementation files and the unit tests. */
#pragma once
#include <filament.h>

struct _p_Filament {
  MPI_Comm             comm;
  PetscInt             N, dim;
  PetscReal            mu, sigma, K, d_over_a;
  FilamentFlow         flow;
  FilamentHydro        hydro;
  FilamentMobilityType mobtype;
  PetscReal            init_angle; /* radians */
  PetscReal            init_perturb;
  PetscInt             init_perturb_mode;
  PetscBool            paper_units;
  PetscBool            setup;
  /* derived in SetUp */
  PetscReal a, d, B, H, mu0;
  PetscReal *F; /* work: forces, n */
  PetscReal *dF; /* work: dense force Jacobian, n*n */
  PetscReal *soa; /* work: x, y, F_x, F_y as separate arrays (4 N) for the planar pair loops */
  PetscBool  use_cuda;
  void      *cuda; /* ofcuda context, opaque here */
};

/* CUDA backend, src/filament_cuda.c: every entry fails with a clear message in a build without CUDA */
PETSC_INTERN PetscErrorCode FilamentCUDAAvailable(PetscBool *);
PETSC_INTERN PetscErrorCode FilamentCUDASetUp(Filament);
PETSC_INTERN PetscErrorCode FilamentCUDAVelocityBatch(Filament, PetscInt nb, PetscReal t, const PetscReal R[], PetscReal V[]);
PETSC_INTERN PetscErrorCode FilamentCUDADestroy(Filament);

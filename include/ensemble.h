/* Ensemble: nb filaments that share everything but mu (N, dim, the flow and sigma, the hydrodynamics), integrated in
   lock step by one PETSc TS on their stacked state (R_0, ..., R_{nb-1}, tau): one step size for all, and each member's
   error held to the tolerance on its own (with rodas5p, the default, the step's error is the largest of the members'
   weighted norms, not their average). The implicit step's matrix is block diagonal, one dense LU per member, on the
   host (LAPACK) or on the device (cuSOLVER, with the CUDA backend), and with the CUDA backend every right-hand side of
   the ensemble is one kernel launch. For parameter sweeps (orbitsweep -sweep_batch), where it turns nb small,
   latency-bound GPU steps into one. Same -integ_ options as the Integrator.
   It owns its TS (adaptive and frozen) and the block LU factors; it borrows the members' filaments. Lifecycle:
   EnsembleCreate (sizes, the TS), EnsembleSetFromOptions (-integ_*, the TS's set-up), the integrations,
   EnsembleDestroy. */
#pragma once
#include <integrator.h>

typedef struct _p_Ensemble *Ensemble;

/* fil[]: nb set-up filaments, borrowed (they must outlive the Ensemble) */
PETSC_EXTERN PetscErrorCode EnsembleCreate(PetscInt nb, const Filament fil[], Ensemble *);
PETSC_EXTERN PetscErrorCode EnsembleSetFromOptions(Ensemble);
/* R0, R1: nb x N dim, member-major. A failure is a PETSc error whose message names the member that caused it. */
PETSC_EXTERN PetscErrorCode EnsembleIntegrate(Ensemble, PetscReal t0, PetscReal t1, const PetscReal R0[],
                                              PetscReal R1[]);
/* Replays the step sizes h[] of an Integrator's record (IntegratorGetRecord) from t0 for every member: frozen maps. */
PETSC_EXTERN PetscErrorCode EnsembleIntegrateSteps(Ensemble, PetscReal t0, PetscReal t1, PetscInt nsteps,
                                                   const PetscReal h[], const PetscReal R0[], PetscReal R1[]);
/* steps, rejects, Jacobian assemblies (of the whole ensemble); rhs and solves count ensemble evaluations */
PETSC_EXTERN PetscErrorCode EnsembleGetStats(Ensemble, IntegratorStats *);
PETSC_EXTERN PetscErrorCode EnsembleGetDescription(Ensemble, char *buf, size_t len);
PETSC_EXTERN PetscErrorCode EnsembleDestroy(Ensemble *);

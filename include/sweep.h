/* Sweep: dynamical phases over a (mu, sigma) grid or a list of points (paper Fig. 3). Each point is evolved from the
   straight start for -sweep_periods periods with -sweep_strobe snapshots per period and classified (Phase). Point i
   runs on rank i mod size of the Sweep's communicator with its own PETSC_COMM_SELF Filament and Integrator (or, with
   -sweep_batch, an Ensemble of consecutive points of one sigma); the only shared state is the output directory: one
   HDF5 file per point, written atomically (checkpoints every -sweep_checkpoint_interval s), so a rerun skips finished
   points and continues partial ones bitwise; rank 0 assembles the summary at the end.

   Lifecycle: SweepCreate, SweepSetFromOptions (the -sweep_ options, -progress, -quiet and the classifier's -phase_
   options), SweepSetUp (the point list, the device choice, the model and integrator options checked once, the output
   directory created and checked), SweepView, SweepRun, SweepDestroy. Under -help, SweepSetUp only lists the model's
   and the integrator's options and the sweep is not run. */
#pragma once
#include <petscsys.h>
#include <petscviewer.h>

typedef struct _p_Sweep *Sweep;

PETSC_EXTERN PetscErrorCode SweepCreate(MPI_Comm, Sweep *);
PETSC_EXTERN PetscErrorCode SweepSetFromOptions(Sweep);
PETSC_EXTERN PetscErrorCode SweepSetUp(Sweep);
/* the run's header line (points, model size, periods, ranks, integrator, directory) and the classifier, on the
   viewer's first rank */
PETSC_EXTERN PetscErrorCode SweepView(Sweep, PetscViewer);
/* Runs, continues or skips this rank's points, then rank 0 classifies every point file and writes the summary and
   its table. Integration failures are recorded in the point files, not returned; a signal (SIGINT, SIGTERM) saves
   the running points as partial and returns PETSC_ERR_SIG. */
PETSC_EXTERN PetscErrorCode SweepRun(Sweep);
PETSC_EXTERN PetscErrorCode SweepGetQuiet(Sweep, PetscBool *);
/* after SweepRun: the points rank 0 found failed or missing (0 on the other ranks) */
PETSC_EXTERN PetscErrorCode SweepGetFailedCount(Sweep, PetscInt *);
/* after SweepRun: whether a point file or the summary of this rank went to a fallback file (its message names it) */
PETSC_EXTERN PetscErrorCode SweepGetWroteFallback(Sweep, PetscBool *);
PETSC_EXTERN PetscErrorCode SweepDestroy(Sweep *);

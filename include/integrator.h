/* Integrator: a PETSc TS over the filament ODE, made autonomous by carrying the time as the last state
   entry (Rosenbrock methods then keep their order in the periodic flow). Integrates exactly to the end
   time; records the accepted step sequence and replays it (a smooth map for derivatives). Prefix -integ_.
   It owns two TS (the adaptive one and the frozen replay), the record of the last integration's steps and the
   implicit step's matrices and factors; it borrows its Filament. Lifecycle: IntegratorCreate (the TS with their
   defaults), IntegratorSetFrame, IntegratorSetFromOptions (reads -integ_* and the TS's options), IntegratorSetUp
   (resolves the frame and the backends, allocates, attaches the problem; every operation calls it when needed), the
   integrations, IntegratorView, IntegratorDestroy. */
#pragma once
#include <petscts.h>
#include <filament.h>

typedef struct _p_Integrator *Integrator;

/* Where an implicit step's matrix shift I - J is assembled, factored and solved (-integ_jacobian_type) */
typedef enum { INTEGRATOR_JACOBIAN_AUTO, INTEGRATOR_JACOBIAN_CPU, INTEGRATOR_JACOBIAN_CUDA } IntegratorJacobianType;
PETSC_EXTERN const char *const IntegratorJacobianTypes[];

/* The axes the state is integrated in (-integ_frame): the lab's, or axes that turn with the filament (planar, CPU);
   auto (the default) resolves to corotating where that frame is available and to lab otherwise */
typedef enum { INTEGRATOR_FRAME_LAB, INTEGRATOR_FRAME_COROTATING, INTEGRATOR_FRAME_AUTO } IntegratorFrame;
PETSC_EXTERN const char *const IntegratorFrames[];

typedef struct {
  PetscInt steps, rejects; /* accepted and rejected steps */
  PetscInt rhs, jac;       /* right-hand side (filament) evaluations, Jacobian assemblies */
  PetscInt solves;         /* linear solves (Krylov iterations; one per solve with the default LU) */
  PetscInt runs;           /* integrations */
} IntegratorStats;

typedef PetscErrorCode (*IntegratorStepMonitor)(void *ctx, PetscReal t0, const PetscReal R0[], PetscReal t1,
                                                const PetscReal R1[]);

PETSC_EXTERN PetscErrorCode IntegratorCreate(Filament, Integrator *);
PETSC_EXTERN PetscErrorCode IntegratorSetFromOptions(Integrator);
PETSC_EXTERN PetscErrorCode IntegratorSetUp(Integrator);
PETSC_EXTERN PetscErrorCode IntegratorView(Integrator, PetscViewer);
PETSC_EXTERN PetscErrorCode IntegratorDestroy(Integrator *);
PETSC_EXTERN PetscErrorCode IntegratorRegisterAll(void);
PETSC_EXTERN PetscErrorCode
IntegratorRegisterRodas5P(void); /* TS type "rodas5p" (src/rodas5p.c); called by IntegratorRegisterAll */

PETSC_EXTERN PetscErrorCode IntegratorIntegrate(Integrator, PetscReal t0, PetscReal t1, const PetscReal R0[],
                                                PetscReal R1[]);
PETSC_EXTERN PetscErrorCode IntegratorIntegrateFrozen(Integrator, const PetscReal R0[], PetscReal R1[]);
PETSC_EXTERN PetscErrorCode IntegratorIntegrateSteps(Integrator, PetscReal t0, PetscReal t1, PetscInt n,
                                                     const PetscReal h[], const PetscReal R0[], PetscReal R1[]);
PETSC_EXTERN PetscErrorCode IntegratorGetStats(Integrator, IntegratorStats *);
PETSC_EXTERN PetscErrorCode IntegratorAddStats(Integrator,
                                               const IntegratorStats *); /* work done elsewhere for its filament */
PETSC_EXTERN PetscErrorCode IntegratorGetFilament(Integrator, Filament *);
PETSC_EXTERN PetscErrorCode IntegratorGetDescription(Integrator, char *buf, size_t len);
/* One line on what the device step's solver did (factors, inverses from an LU, updates, corrections a solve, solves
   by the LU); an empty string when the step is not on the device. */
PETSC_EXTERN PetscErrorCode IntegratorGetStepSolverSummary(Integrator, char *buf, size_t len);
PETSC_EXTERN PetscErrorCode IntegratorGetTolerances(Integrator, PetscReal *rtol, PetscReal *atol);
PETSC_EXTERN PetscErrorCode IntegratorSetTolerances(Integrator, PetscReal rtol, PetscReal atol);
PETSC_EXTERN PetscErrorCode IntegratorSetStepMonitor(Integrator, IntegratorStepMonitor, void *ctx);
PETSC_EXTERN PetscErrorCode IntegratorGetRecordedSteps(Integrator, PetscInt *n);
PETSC_EXTERN PetscErrorCode
    IntegratorSetFrame(Integrator, IntegratorFrame); /* before IntegratorSetFromOptions: -integ_frame's default */
/* lab or corotating, as resolved by IntegratorSetUp */
PETSC_EXTERN PetscErrorCode IntegratorGetFrame(Integrator, IntegratorFrame *);
/* The tangent of a replay of steps h[] (src/tangent.c): dR1 = (d R1/d R0) dR0 for k directions (n x k, column-major) */
PETSC_EXTERN PetscErrorCode IntegratorTangentSteps(Integrator, PetscReal t0, PetscReal t1, PetscInt n,
                                                   const PetscReal h[], const PetscReal R0[], PetscInt k,
                                                   const PetscReal dR0[], PetscReal R1[], PetscReal dR1[]);
/* The stored linearization of a record (src/tangent.c): its products along a few directions cost analytic Jacobian
   products and solves with the kept factors, no Jacobian matrix and no factorization */
typedef struct _n_IntegratorLinearization *IntegratorLinearization;
typedef enum { INTEGRATOR_DIFFERENCE_CENTRAL, INTEGRATOR_DIFFERENCE_FORWARD } IntegratorDifference;
PETSC_EXTERN PetscErrorCode IntegratorLinearizationCreate(Integrator, IntegratorLinearization *);
PETSC_EXTERN PetscErrorCode IntegratorLinearizationSetUp(IntegratorLinearization, PetscReal t0, PetscInt n,
                                                         const PetscReal h[], const PetscReal R0[], size_t max_bytes,
                                                         PetscReal R1[]);
PETSC_EXTERN PetscErrorCode IntegratorLinearizationApply(IntegratorLinearization, IntegratorDifference, PetscInt k,
                                                         const PetscReal dR0[], PetscReal dR1[]);
PETSC_EXTERN PetscErrorCode IntegratorLinearizationGetComplete(IntegratorLinearization, PetscBool *complete,
                                                               PetscReal R1[]);
/* The next IntegratorIntegrate() fills L as it runs (its own factors, no replay), the factors within max_bytes;
   NULL stops it. Rodas5P on the CPU only: elsewhere nothing is captured and L stays incomplete. */
PETSC_EXTERN PetscErrorCode IntegratorCaptureLinearization(Integrator, IntegratorLinearization L, size_t max_bytes);
PETSC_EXTERN PetscErrorCode IntegratorLinearizationDestroy(IntegratorLinearization *);
PETSC_EXTERN PetscErrorCode IntegratorTangentSupported(Integrator, PetscBool *ok, char why[], size_t len);
PETSC_EXTERN PetscErrorCode IntegratorGetRecord(Integrator, PetscReal *t0, PetscReal *t1, PetscInt *n,
                                                const PetscReal **h); /* what the frozen replay replays */

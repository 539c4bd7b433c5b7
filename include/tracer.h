/* Tracer: passive tracers and an Eulerian velocity probe in the flow of the filament (paper Sec. III D).
   Velocity U(r, t) = U0(r, t) + sum_i G(r - R_i) F_i with the point-to-sphere Green's function
   G(R) = 1/(8 pi eta R) [I + RR/R^2 + d^2/(4R^2) (I/3 - RR/R^2)] (the exact flow outside a translating
   sphere of diameter d; inside a bead, R < d/2, its surface value 1/(3 pi eta d) I). Tracers are always 3-D.
   They are advanced per accepted filament step (IntegratorSetStepMonitor) by classical RK4, the filament
   state at the stage times from the cubic Hermite interpolant of the step. Options prefix -tracers_.
   It owns the tracer positions and its work space; it borrows its Filament and the IOStream it writes its tables
   to. Lifecycle:
   TracerCreate, TracerSetFromOptions (-tracers_*), TracerSetStream / TracerAttach (the integrator's step monitor),
   TracerBegin / TracerRelease / TracerRecord while the run goes, TracerView, TracerDestroy. */
#pragma once
#include <integrator.h>
#include <io.h>

typedef struct _p_Tracer *Tracer;

PETSC_EXTERN PetscErrorCode TracerCreate(Filament, Tracer *);
PETSC_EXTERN PetscErrorCode TracerSetFromOptions(Tracer);
PETSC_EXTERN PetscErrorCode TracerView(Tracer, PetscViewer);
PETSC_EXTERN PetscErrorCode TracerDestroy(Tracer *);
PETSC_EXTERN PetscErrorCode TracerIsActive(Tracer, PetscBool *); /* tracers or a probe were asked for */
PETSC_EXTERN PetscErrorCode TracerGetStartPeriod(Tracer, PetscInt *);

/* Physics on raw arrays: R[N*dim] filament, F[N*dim] bead forces, X[np*3] points, U[np*3] velocities */
PETSC_EXTERN PetscErrorCode TracerDisturbance(Tracer, const PetscReal R[], const PetscReal F[], PetscInt np,
                                              const PetscReal X[], PetscReal U[]); /* sum_i G F_i */
PETSC_EXTERN PetscErrorCode TracerVelocity(Tracer, PetscReal t, const PetscReal R[], PetscInt np, const PetscReal X[],
                                           PetscReal U[]); /* U0 + sum_i G F_i(R) */

/* Tracer positions */
PETSC_EXTERN PetscErrorCode TracerSetPoints(Tracer, PetscInt np, const PetscReal X[]);
PETSC_EXTERN PetscErrorCode TracerGetPoints(Tracer, PetscInt *np, const PetscReal **X);
PETSC_EXTERN PetscErrorCode TracerPlaceCircles(
    Tracer, const PetscReal R[]); /* -tracers_circles etc., centred on -tracers_center or the centre of mass of R */

/* One RK4 step of every tracer over [t0, t1] given the filament state and velocity at both ends */
PETSC_EXTERN PetscErrorCode TracerAdvance(Tracer, PetscReal t0, const PetscReal R0[], const PetscReal V0[],
                                          PetscReal t1, const PetscReal R1[], const PetscReal V1[]);

/* Driving from a time integration: TracerSetStream adds the /tracers tables to the run's output stream (every row
   goes there, so memory stays bounded whatever the run's length); TracerAttach sets the step monitor; TracerBegin
   samples the probe at the run's start; TracerRelease places the circles and starts advecting; TracerRecord appends
   the positions as a row; TracerUpdateStream sets the attributes that change (steps, release), for the next flush. */
PETSC_EXTERN PetscErrorCode TracerSetStream(Tracer, IOStream);
PETSC_EXTERN PetscErrorCode TracerUpdateStream(Tracer);
PETSC_EXTERN PetscErrorCode TracerAttach(Tracer, Integrator);
PETSC_EXTERN PetscErrorCode TracerBegin(Tracer, PetscReal t, const PetscReal R[]);
PETSC_EXTERN PetscErrorCode TracerRelease(Tracer, PetscReal t, const PetscReal R[]);
PETSC_EXTERN PetscErrorCode TracerRecord(Tracer, PetscReal t);
PETSC_EXTERN PetscErrorCode TracerStepMonitor(void *ctx, PetscReal t0, const PetscReal R0[], PetscReal t1,
                                              const PetscReal R1[]);
/* Restart: if path has /tracers/positions with a row at time t (bitwise), continue those tracers from it */
PETSC_EXTERN PetscErrorCode TracerLoad(Tracer, const char *path, PetscReal t, PetscBool *restored);
PETSC_EXTERN PetscErrorCode TracerGetCost(Tracer, PetscInt *steps, PetscLogDouble *seconds);

/* Filament: the bead-spring model of Agrawal & Mitra (docs/model.md).
   Parameters and their nondimensionalisation, elastic energy and forces, Rotne-Prager-Yamakawa
   mobility, background flow, the full velocity (ODE right-hand side) and its exact Jacobian,
   curvature maps and initial states. Units: L = 1, time 1/S, 8 pi eta = 1.
   It owns its parameters, the work space of the forces and, with the CUDA backend, the device buffers of the
   velocity and the step. Lifecycle: FilamentCreate, the setters, FilamentSetFromOptions (the model's options,
   unprefixed: -N, -mu, -sigma, ...), FilamentSetUp (derived constants, work space, the backend's choice), the physics,
   FilamentView, FilamentDestroy. Integrator, Strobe, Ensemble and Tracer borrow it: destroy it after them. */
#pragma once
#include <petscsys.h>
#include <petscviewer.h>

typedef enum { FILAMENT_FLOW_PERIODIC, FILAMENT_FLOW_STEADY, FILAMENT_FLOW_EXTENSION, FILAMENT_FLOW_NONE } FilamentFlow;
typedef enum { FILAMENT_HYDRO_RPY, FILAMENT_HYDRO_LOCAL } FilamentHydro;
typedef enum { FILAMENT_MOBILITY_CPU, FILAMENT_MOBILITY_CUDA, FILAMENT_MOBILITY_AUTO } FilamentMobilityType;
PETSC_EXTERN const char *const FilamentFlows[];
PETSC_EXTERN const char *const FilamentHydros[];
PETSC_EXTERN const char *const FilamentMobilityTypes[];

typedef struct _p_Filament *Filament;

PETSC_EXTERN PetscErrorCode FilamentCreate(MPI_Comm, Filament *);
PETSC_EXTERN PetscErrorCode FilamentSetFromOptions(Filament);
PETSC_EXTERN PetscErrorCode FilamentSetUp(Filament);
PETSC_EXTERN PetscErrorCode FilamentView(Filament, PetscViewer);
PETSC_EXTERN PetscErrorCode FilamentDestroy(Filament *);
PETSC_EXTERN PetscErrorCode FilamentDuplicate(Filament, Filament *); /* same model, own work space, set up */

/* Programmatic setters (call before SetFromOptions so the command line wins) */
PETSC_EXTERN PetscErrorCode FilamentSetBeads(Filament, PetscInt N, PetscInt dim);
PETSC_EXTERN PetscErrorCode FilamentSetParameters(Filament, PetscReal mu, PetscReal sigma, PetscReal K,
                                                  PetscReal d_over_a);
PETSC_EXTERN PetscErrorCode FilamentSetMu(Filament, PetscReal mu);
PETSC_EXTERN PetscErrorCode FilamentSetFlow(Filament, FilamentFlow);
PETSC_EXTERN PetscErrorCode FilamentSetHydro(Filament, FilamentHydro);

PETSC_EXTERN PetscErrorCode FilamentGetBeads(Filament, PetscInt *N, PetscInt *dim);
PETSC_EXTERN PetscErrorCode FilamentGetStateSize(Filament, PetscInt *n);
PETSC_EXTERN PetscErrorCode FilamentGetPeriod(Filament, PetscReal *T);
PETSC_EXTERN PetscErrorCode FilamentGetParameters(Filament, PetscReal *mu, PetscReal *sigma, PetscReal *K,
                                                  PetscReal *d_over_a);
PETSC_EXTERN PetscErrorCode FilamentGetGeometry(Filament, PetscReal *a, PetscReal *d);
PETSC_EXTERN PetscErrorCode FilamentGetFlow(Filament, FilamentFlow *);
PETSC_EXTERN PetscErrorCode FilamentGetHydro(Filament, FilamentHydro *);
PETSC_EXTERN PetscErrorCode FilamentGetMu(Filament, PetscReal *mu);
PETSC_EXTERN PetscErrorCode FilamentGetInitAngle(Filament, PetscReal *radians);
/* -init_perturb and -init_perturb_mode: FilamentInitialState() displaces bead i by amplitude sin(mode pi i/(N-1)) */
PETSC_EXTERN PetscErrorCode FilamentGetInitPerturbation(Filament, PetscReal *amplitude, PetscInt *mode);
PETSC_EXTERN PetscErrorCode FilamentGetMobilityType(Filament, FilamentMobilityType *);

/* Physics on raw arrays R[N*dim] (bead-major: x0 y0 [z0] x1 y1 ...) */
PETSC_EXTERN PetscErrorCode FilamentEnergy(Filament, const PetscReal R[], PetscReal *Ebend, PetscReal *Estretch);
PETSC_EXTERN PetscErrorCode FilamentForces(Filament, const PetscReal R[], PetscReal F[]);
PETSC_EXTERN PetscErrorCode FilamentForceJacobian(Filament, const PetscReal R[],
                                                  PetscReal dFdR[]); /* dense n x n, row-major */
PETSC_EXTERN PetscErrorCode FilamentMobilityApply(Filament, const PetscReal R[], const PetscReal F[], PetscReal U[]);
PETSC_EXTERN PetscErrorCode FilamentMobilityMatrix(Filament, const PetscReal R[], PetscReal M[]); /* dense n x n */
PETSC_EXTERN PetscErrorCode FilamentFlowGradient(Filament, PetscReal t, PetscReal G[9]); /* U0 = G R, G row-major 3x3 */
PETSC_EXTERN PetscErrorCode FilamentFlowGradientRate(Filament, PetscReal t, PetscReal dGdt[9]);
PETSC_EXTERN PetscErrorCode FilamentVelocity(Filament, PetscReal t, const PetscReal R[], PetscReal V[]);
PETSC_EXTERN PetscErrorCode FilamentVelocityBatch(Filament, PetscInt nb, PetscReal t, const PetscReal R[],
                                                  PetscReal V[]);
/* V of nb filaments that share everything but mu (the stiffness): the members of an Ensemble. R, V: nb x N dim. With
   the CUDA backend one launch for all of them; FilamentEnsembleCompatible() says whether fil[] qualifies, and why not.
 */
PETSC_EXTERN PetscErrorCode FilamentVelocityEnsemble(PetscInt nb, const Filament fil[], PetscReal t,
                                                     const PetscReal R[], PetscReal V[]);
PETSC_EXTERN PetscErrorCode FilamentEnsembleCompatible(PetscInt nb, const Filament fil[], PetscBool *ok, char why[],
                                                       size_t len);
PETSC_EXTERN PetscErrorCode FilamentVelocityJacobian(Filament, PetscReal t, const PetscReal R[], PetscInt ld,
                                                     PetscReal J[]); /* dense, column-major, leading dim ld */
/* dV = (dV/dR) dR for k directions (columns of dR and dV, leading dimension ld), analytic, without the matrix; CPU */
PETSC_EXTERN PetscErrorCode FilamentVelocityJacobianApply(Filament, PetscReal t, const PetscReal R[], PetscInt k,
                                                          PetscInt ld, const PetscReal dR[], PetscReal dV[]);

/* Observables and maps */
PETSC_EXTERN PetscErrorCode FilamentCurvature(Filament, const PetscReal R[], PetscReal kappa[]); /* N-2 values */
PETSC_EXTERN PetscErrorCode FilamentFromCurvature(Filament, const PetscReal kappa[], PetscReal R[]);
PETSC_EXTERN PetscErrorCode FilamentBondStrain(Filament, const PetscReal R[], PetscReal *maxstrain);
PETSC_EXTERN PetscErrorCode FilamentMinDistance(Filament, const PetscReal R[],
                                                PetscReal *dmin); /* non-neighbour pairs, units of d */
PETSC_EXTERN PetscErrorCode FilamentOrientation(Filament, const PetscReal R[],
                                                PetscReal *angle);         /* end-to-end angle from x */
PETSC_EXTERN PetscErrorCode FilamentInitialState(Filament, PetscReal R[]); /* -init straight (+ perturbation) */

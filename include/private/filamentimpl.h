/* Private layout of Filament, for the implementation files and the unit tests. */
#pragma once
#include <filament.h>
#include <petscblaslapack.h>

/* the device step's linear solver (cuda/ofcuda.h: OFCUDA_STEP_LU, OFCUDA_STEP_INVERSE, in that order) */
typedef enum { FILAMENT_STEP_SOLVER_LU, FILAMENT_STEP_SOLVER_INVERSE } FilamentStepSolver;
PETSC_INTERN const char *const FilamentStepSolvers[];

/* The velocity backend as a table of operations, the way PETSc's impls/ are: FilamentSetUp() resolves -mobility_type
   and installs one table (the CPU's in src/filament.c, FilamentOpsCUDA in src/filament_cuda.c), and the velocity's
   call sites call through it. The device step (FilamentCUDAStep* below) is no entry: its variant is chosen once by the
   Integrator's and the Ensemble's IntegratorSetUp through their PC (-integ_jacobian_type), and it runs with either
   velocity backend. */
typedef struct {
  FilamentMobilityType type; /* FILAMENT_MOBILITY_CPU or FILAMENT_MOBILITY_CUDA: the resolved choice */
  const char          *name; /* as FilamentView() prints it */
  PetscErrorCode (*available)(PetscBool *); /* whether this process can run it (-mobility_type auto asks) */
  PetscErrorCode (*setup)(Filament);        /* its contexts, after the work space of FilamentSetUp() */
  PetscErrorCode (*destroy)(Filament);      /* their release; the filament can be set up again */
  PetscErrorCode (*velocitybatch)(Filament, PetscInt nb, PetscReal t, const PetscReal R[], PetscReal V[]);
  PetscErrorCode (*velocityensemble)(PetscInt nb, const Filament fil[], PetscReal t, const PetscReal R[],
                                     PetscReal V[]);
} FilamentOps;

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
  const FilamentOps *ops; /* the velocity backend (FilamentSetUp; the CPU's until then) */
  void      *cuda; /* ofcuda context of the CUDA velocity, opaque here */
  void      *cudastep; /* ofcuda_step: the implicit step's matrix on the device, created on first use */
  void      *cudablock; /* a second ofcuda_step: the block tangent (FilamentCUDATangentSteps), created on first use */
  PetscReal *band;     /* work: banded force Jacobian (N x 5 x 9) and (dG/dt) R (n) for the device step */
  PetscBool  step_emulate; /* tests: the device step on the host (its kernels' code, BLAS and LAPACK), no GPU needed */
  FilamentStepSolver
                step_solver; /* the device step's solver: FILAMENT_STEP_SOLVER_LU or _INVERSE (-integ_step_solver) */
  PetscReal    *ensBH;   /* the CUDA ensemble velocity on this (member 0): the members' B, then their H */
  PetscInt      nens;    /* its capacity, members */
  PetscReal    *jvw;     /* work of FilamentVelocityJacobianApply(): the force band, then directions and their dF */
  PetscInt      jvcap;   /* its capacity, reals */
};

/* The velocity, its Jacobian and the flow gradient in axes turned by theta against the lab's (src/filament.c; the
   Integrator's co-rotating frame); theta = 0 gives the lab's, bitwise. CPU only. */
PETSC_INTERN PetscErrorCode FilamentFlowGradientInFrame(Filament, PetscReal t, PetscReal theta, PetscReal G[9],
                                                        PetscReal dGdt[9], PetscReal dGdtheta[9]);
PETSC_INTERN PetscErrorCode FilamentVelocityInFrame(Filament, PetscReal t, PetscReal theta, const PetscReal R[],
                                                    PetscReal V[]);
PETSC_INTERN PetscErrorCode FilamentVelocityJacobianInFrame(Filament, PetscReal t, PetscReal theta, const PetscReal R[],
                                                            PetscInt ld, PetscReal J[]);
PETSC_INTERN PetscErrorCode FilamentVelocityJacobianApplyInFrame(Filament, PetscReal t, PetscReal theta,
                                                                 const PetscReal R[], PetscInt k, PetscInt ld,
                                                                 const PetscReal dR[], PetscReal dV[]);

/* dF/dR in band storage: block (j, k = j + o - 2) at band[(5 j + o) 9 + 3 r + c], N x 5 blocks of 3 x 3 */
PETSC_INTERN PetscErrorCode FilamentForceJacobianBand(Filament, const PetscReal R[], PetscReal band[]);

/* CUDA backend, src/filament_cuda.c: the velocity's table, whether a device is visible, and the device step. In a
   build without CUDA every entry but the availability, the destroys, the statistics and the solver's choice fails with
   a clear message. */
PETSC_INTERN const FilamentOps FilamentOpsCUDA;
PETSC_INTERN PetscErrorCode    FilamentCUDAAvailable(PetscBool *);
/* The implicit step's P = shift I - J (the integrator's IJacobian, order n + 1) assembled, factored and solved on the
   device: see ofcuda_step in cuda/ofcuda.h. GetMatrix copies the assembled P (column-major, ld n + 1) back, for tests.
 */
PETSC_INTERN PetscErrorCode FilamentCUDAStepAssemble(Filament, PetscReal t, const PetscReal R[], PetscReal shift);
PETSC_INTERN PetscErrorCode FilamentCUDAStepDestroy(Filament); /* the step's device matrix and work, if any */
PETSC_INTERN PetscErrorCode FilamentCUDAStepGetMatrix(Filament, PetscReal P[]);
PETSC_INTERN PetscErrorCode FilamentCUDAStepFactor(Filament, PetscBool *singular);
PETSC_INTERN PetscErrorCode FilamentCUDAStepSolve(Filament, const PetscReal b[], PetscReal x[]);
/* All stages of a Rosenbrock step (transformed form, a and C row-major stages x stages, weights m) with the factored
   P, resident on the device (ofcuda_step_stages in cuda/ofcuda.h): X0 in, X1 = X0 + sum m_j u_j and the last stage's
   u out; graph: as one CUDA graph a step. *done false: the caller does the step by FilamentCUDAStepSolve (a solve
   missed its bound, the LU serves this P, or the velocity runs on the CPU). */
PETSC_INTERN PetscErrorCode FilamentCUDAStepStages(Filament, PetscInt stages, const PetscReal a[], const PetscReal C[],
                                                   const PetscReal m[], PetscReal h, const PetscReal X0[],
                                                   PetscReal X1[], PetscReal ulast[], PetscBool graph,
                                                   PetscBool *done);
/* Factor and Solve in two halves: Start enqueues on the member's own stream, Finish waits (an Ensemble overlaps its
   members' device work this way); each Start must be finished before that filament's next call. */
PETSC_INTERN PetscErrorCode FilamentCUDAStepFactorStart(Filament);
PETSC_INTERN PetscErrorCode FilamentCUDAStepFactorFinish(Filament, PetscBool *singular);
PETSC_INTERN PetscErrorCode FilamentCUDAStepSolveStart(Filament, const PetscReal b[]);
PETSC_INTERN PetscErrorCode FilamentCUDAStepSolveFinish(Filament, PetscReal x[]);
/* What the device step's solver did since the step was created: factors, inverses rebuilt from an LU, Newton-Schulz
   updates, solves, corrections, solves by the LU, the largest ||I - P X||_F and accepted backward error (see
   cuda/ofcuda.h). All zero before the first assembly or with no CUDA build. */
typedef struct {
  PetscInt64 factors, fresh, rescued, updates, solves, corrections, late, fallbacks;
  PetscInt64 steps, redone; /* steps whose stages ran resident (FilamentCUDAStepStages); of them, handed back */
  PetscInt64 graphs;        /* CUDA graphs captured for them */
  PetscInt   graph_error;   /* the CUDA error that turned the graphs off, 0 if none */
  PetscReal  emax, bemax;
} FilamentStepStats;
PETSC_INTERN PetscErrorCode FilamentCUDAStepGetStats(Filament, FilamentStepStats *);
/* The tangent of nsteps Rosenbrock steps of sizes h (transformed tableau: stages, gamma, a, C, m as in src/rodas5p.c)
   from the lab-axes state x = (R, tau), with k directions dx (n + 1 x k, column-major), both advanced in place: the
   steps of src/tangent.c's TangentStep with every matrix assembled, multiplied and factored where the device step's
   are (on the GPU, or emulated on the host); kstep: K_i's central-difference step in bond lengths. */
PETSC_INTERN PetscErrorCode FilamentCUDATangentSteps(Filament, PetscInt stages, PetscReal gamma, const PetscReal a[],
                                                     const PetscReal C[], const PetscReal m[], PetscInt nsteps,
                                                     const PetscReal h[], PetscReal kstep, PetscReal x[], PetscInt k,
                                                     PetscReal dx[]);
PETSC_INTERN PetscErrorCode FilamentCUDAStepSetSolver(Filament, FilamentStepSolver);

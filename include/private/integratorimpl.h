/* Parts of the Integrator shared with the Ensemble (src/ensemble.c). */
#pragma once
#include <integrator.h>
#include <private/filamentimpl.h>

/* The options that an Integrator and an Ensemble share (prefix integ_): the first step, the strain guard, where the
   implicit step's matrix is assembled and solved, and the device step's solver. IntegratorCommonDefaults() sets the
   defaults, IntegratorCommonRead() reads them inside an options block (PetscOptionsBegin .. End) and checks them. */
typedef struct {
  PetscReal              dt0;        /* first step of every integration, 1/S */
  PetscReal              max_strain; /* stop with a diagnosis when a bond strain exceeds this (0: never) */
  IntegratorJacobianType jactype;    /* cpu, cuda or auto */
  PetscBool              emulate;    /* the device step on the host (tests) */
  FilamentStepSolver     solver;     /* the device step's solves */
} IntegratorCommon;
PETSC_INTERN PetscErrorCode IntegratorCommonDefaults(IntegratorCommon *);
PETSC_INTERN PetscErrorCode IntegratorCommonRead(PetscOptionItems *PetscOptionsObject, IntegratorCommon *);
/* the filament's device step as the options ask (emulation and solver) */
PETSC_INTERN PetscErrorCode IntegratorCommonApply(const IntegratorCommon *, Filament);

/* a I + b J of the autonomous filament system at x = (R, tau) into the column-major P (order and leading dimension
   N dim + 1): the matrix of an implicit step, exactly as the Integrator's IJacobian assembles it on the CPU. */
PETSC_INTERN PetscErrorCode IntegratorStepMatrix(Filament, const PetscReal x[], PetscReal a, PetscReal b,
                                                 PetscReal P[]);

/* The Integrator's TS defaults (options prefix integ_, rodas5p, rtol = atol = 5e-11, the step budget, exact final
   time), its rule that -integ_ts_type rosw means RODASP (after TSSetFromOptions), and "type [subtype] rtol r atol a" of
   a TS: the Ensemble's TS is configured and described by the same three. */
PETSC_INTERN PetscErrorCode IntegratorTSDefaults(TS);
PETSC_INTERN PetscErrorCode IntegratorTSDefaultRosW(TS);
PETSC_INTERN PetscErrorCode IntegratorTSDescription(TS, char *buf, size_t len);

/* The TS's right-hand side and its Jacobian (a = 0, b = 1: column-major, order and leading dimension nx) at a state x
   of nx = IntegratorGetStateSize() entries ((R, tau), or (r, tau, theta) with -integ_frame corotating): for tests. */
PETSC_INTERN PetscErrorCode IntegratorGetStateSize(Integrator, PetscInt *nx);
/* whether IntegratorTangentSteps() runs on the device step's object (the device step in lab axes) */
PETSC_INTERN PetscErrorCode IntegratorTangentOnDevice(Integrator, PetscBool *on);
PETSC_INTERN PetscErrorCode IntegratorStateFunction(Integrator, const PetscReal x[], PetscReal y[]);
PETSC_INTERN PetscErrorCode IntegratorStateJacobian(Integrator, const PetscReal x[], PetscReal J[]);
/* J(x) dX for k directions (nx x k, column-major), analytic, without the matrix */
PETSC_INTERN PetscErrorCode IntegratorStateJacobianApply(Integrator, const PetscReal x[], PetscInt k,
                                                         const PetscReal dX[], PetscReal dY[]);
/* the same where f = IntegratorStateFunction(x) is known (NULL: computed) */
PETSC_INTERN PetscErrorCode IntegratorStateJacobianApplyAt(Integrator, const PetscReal x[], const PetscReal f[],
                                                           PetscInt k, const PetscReal dX[], PetscReal dY[]);

#define INTEGRATOR_RODAS5P_STAGES 8 /* stages of the TS type rodas5p */

/* A Rodas5P step's stages run by the application (src/rodas5p.c, TSRodas5PSetStages_C): fn(ts, h, X0, X, ulast,
   &done, &failed, ctx) */
typedef PetscErrorCode (*TSRodas5PStagesFn)(TS, PetscReal h, Vec X0, Vec X, Vec ulast, PetscBool *done,
                                            PetscBool *failed, void *ctx);

/* Rodas5P's transformed coefficients (src/rodas5p.c): a and C row-major, stages x stages (8) */
PETSC_INTERN PetscErrorCode IntegratorRodas5PTableau(PetscInt *stages, PetscReal *gamma, PetscReal a[], PetscReal C[],
                                                     PetscReal m[]);

/* The capture of a linearization from the running map (src/tangent.c; called by the Integrator's step hooks) */
PETSC_INTERN PetscErrorCode IntegratorLinearizationCaptureBegin(IntegratorLinearization, size_t max_bytes);
PETSC_INTERN PetscErrorCode IntegratorLinearizationCaptureStep(IntegratorLinearization, PetscReal h,
                                                               const PetscReal x0[], const PetscReal *const u[],
                                                               const PetscReal *const mf[], const PetscReal W[],
                                                               const PetscBLASInt piv[]);
PETSC_INTERN PetscErrorCode IntegratorLinearizationCaptureEnd(IntegratorLinearization, const PetscReal x1[]);

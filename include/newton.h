/* Newton: the Jacobian-free Newton-Krylov layer shared by Orbit and the continuation's corrector. It solves
   G(y) = 0 for y = (x [, lambda]): the map's m unknowns x, optionally followed by one parameter lambda, with
   G = (F^p(x) - x [, the client's equation]) on a Strobe.
   It owns:
   - the SNES (unpreconditioned GMRES) on a shell Jacobian J (v [, nu]) = (D F^p v - v [+ dF/dlambda nu] [, ...]),
     where dF/dlambda is the client's column (NewtonSetParameterColumn);
   - trial-point failures: a map that cannot be evaluated at a Newton trial point is a domain error (the line search
     backs off), counted, with the last message kept;
   - the convergence test |F^p(x) - x| <= rtol |x| or <= atol, the stop on stagnation, the best iterate;
   - the refinement of the products' step (StrobeRefineDerivativeStep) where GMRES fails, and the solve's retry.
   The client completes the residual and the products through NewtonOps (Orbit: deflation; the continuation: the
   border row and lambda). Lifecycle: NewtonCreate, NewtonSetOptionsPrefix / NewtonSetOps / NewtonSet*,
   NewtonSetFromOptions (the SNES's options, under the prefix), NewtonSetUp (work vectors, the shell, the SNES's
   callbacks), NewtonSolve / NewtonSolveLinear, NewtonView, NewtonDestroy. */
#pragma once
#include <petscsnes.h>
#include <strobe.h>

typedef struct _p_Newton *Newton;

/* Every member may be NULL. ctx is the one given to NewtonSetOps. */
typedef struct {
  /* before the map at y: *ok false when y is outside the problem's domain (not evaluated: a domain error) */
  PetscErrorCode (*prepare)(void *ctx, const PetscReal y[], PetscBool *ok);
  /* completes G(y), given g[0, m) = F^p(x) - x; *merit (in: |F^p(x) - x|) ranks the iterates for the best one */
  PetscErrorCode (*residual)(void *ctx, const PetscReal y[], PetscReal g[], PetscReal *merit);
  /* linearizes at the Newton iterate y (default: the map's steps recorded at y) */
  PetscErrorCode (*linearize)(void *ctx, const PetscReal y[]);
  /* completes J v, given w[0, m) = D F^p v - v [+ dF/dlambda nu] */
  PetscErrorCode (*product)(void *ctx, const PetscReal v[], PetscReal w[]);
  /* the norms the convergence test judges, in: SNES's (|x| at iteration 0: that of the last evaluation); *test false:
     not converged whatever they are */
  PetscErrorCode (*norms)(void *ctx, PetscInt it, PetscReal *xnorm, PetscReal *fnorm, PetscBool *test);
  /* the products' step was just refined after a failed solve (linear: in NewtonSolveLinear), which is repeated */
  PetscErrorCode (*refined)(void *ctx, PetscBool linear);
} NewtonOps;

PETSC_EXTERN PetscErrorCode NewtonCreate(Strobe, PetscInt nparam, Newton *); /* nparam: 0 or 1 (lambda) */
PETSC_EXTERN PetscErrorCode NewtonSetOptionsPrefix(Newton, const char prefix[]);
PETSC_EXTERN PetscErrorCode NewtonSetOps(Newton, const NewtonOps *, void *ctx);
PETSC_EXTERN PetscErrorCode NewtonSetStrobe(Newton, Strobe); /* the map (the continuation's changes with the branch) */
PETSC_EXTERN PetscErrorCode NewtonSetTolerances(Newton, PetscReal rtol, PetscReal atol);
PETSC_EXTERN PetscErrorCode NewtonSetMaxIterations(Newton, PetscInt maxit); /* before NewtonSetFromOptions */
PETSC_EXTERN PetscErrorCode NewtonSetStagnation(Newton, PetscInt k); /* stop when k iterations reduced |G| < 2x */
PETSC_EXTERN PetscErrorCode NewtonSetStopOnSignal(Newton, PetscBool); /* SIGINT/SIGTERM stop the iteration */
PETSC_EXTERN PetscErrorCode NewtonSetRefineOnStall(Newton, PetscBool); /* refine also where Newton stalled */
PETSC_EXTERN PetscErrorCode NewtonSetRestartFromBest(Newton, PetscBool); /* a retry starts at the best iterate */
PETSC_EXTERN PetscErrorCode NewtonSetParameterColumn(Newton, const PetscReal col[]); /* dF/dlambda, m, borrowed */
PETSC_EXTERN PetscErrorCode NewtonSetFromOptions(Newton);
PETSC_EXTERN PetscErrorCode NewtonSetUp(Newton);
PETSC_EXTERN PetscErrorCode NewtonSolve(Newton, Vec y);
PETSC_EXTERN PetscErrorCode NewtonSolveLinear(Newton, Vec b, Vec x, PetscBool refine, KSPConvergedReason *);
PETSC_EXTERN PetscErrorCode NewtonComputeFunction(Newton, Vec y, Vec g);
PETSC_EXTERN PetscErrorCode NewtonGetSNES(Newton, SNES *);
PETSC_EXTERN PetscErrorCode NewtonGetKSP(Newton, KSP *);
PETSC_EXTERN PetscErrorCode NewtonGetConvergedReason(Newton, SNESConvergedReason *);
/* the iterations of the last NewtonSolve, over all its tries */
PETSC_EXTERN PetscErrorCode NewtonGetIterations(Newton, PetscInt *newton, PetscInt *gmres);
PETSC_EXTERN PetscErrorCode NewtonGetLastEvaluation(Newton, const PetscReal **y, const PetscReal **g, PetscReal *ynorm,
                                                    PetscReal *gnorm, PetscBool *valid);
PETSC_EXTERN PetscErrorCode NewtonGetBest(Newton, PetscReal *merit, Vec *y);
PETSC_EXTERN PetscErrorCode NewtonGetTrialFailures(Newton, PetscInt *n, const char **last);
PETSC_EXTERN PetscErrorCode NewtonGetStagnated(Newton, PetscBool *);
PETSC_EXTERN PetscErrorCode NewtonView(Newton, PetscViewer);
PETSC_EXTERN PetscErrorCode NewtonDestroy(Newton *);

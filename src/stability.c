/* Stability: Floquet multipliers. The monodromy D F^p is the map's tangent (StrobeTangent, Rodas5P steps: the default)
   or the frozen-step central difference of the map (StrobeDerivativeStep at -orbit_fd_h; -stab_tangent 0). By default
   it is assembled whole, as one block of m tangent directions, and LAPACK geev gives every multiplier; -stab_dense 0
   wraps the products as a MatShell for SLEPc EPS instead (the leading ones). */
#include <stability.h>
#include <petscblaslapack.h>
#include <private/options.h>

struct _p_Stability {
  Strobe     strobe;
  EPS        eps;
  Mat        A;
  PetscInt   m, nev, k, nunstable;
  PetscInt   neutral;   /* shape space: the multiplier of the rigid rotation (a family of rotated orbits), -1: none */
  PetscReal  neutral_cos;
  PetscBool  dense, solved;
  PetscBool  tangent;   /* the products are the map's tangent (StrobeTangent), not central frozen differences */
  PetscReal  circle_tol, fd_accuracy, wall;
  PetscReal  end_strain; /* curvature space: max bond strain of the filament at the end of the map (-1: not measured) */
  PetscReal
      end_turn; /* curvature space: turn of the end-to-end vector over the map (rad; valid where end_strain >= 0) */
  PetscReal *re, *im, *err, *vec; /* k multipliers, residuals and real eigenvectors (k x m; complex pairs as re, im) */
};

static PetscErrorCode MonodromyMult(Mat A, Vec V, Vec Y)
{
  Stability          s;
  const PetscScalar *v;
  PetscScalar       *y;
  PetscReal          h;

  PetscFunctionBeginUser;
  PetscCall(MatShellGetContext(A, &s));
  PetscCall(StrobeGetDerivativeStep(s->strobe, &h));
  PetscCall(VecGetArrayRead(V, &v));
  PetscCall(VecGetArrayWrite(Y, &y));
  if (s->tangent) PetscCall(StrobeTangent(s->strobe, 1, v, y));
  else PetscCall(StrobeDerivativeStep(s->strobe, v, h, y));
  PetscCall(VecRestoreArrayWrite(Y, &y));
  PetscCall(VecRestoreArrayRead(V, &v));
  PetscFunctionReturn(0);
}

PetscErrorCode StabilityCreate(Strobe strobe, Stability *stab)
{
  Stability s;

  PetscFunctionBeginUser;
  PetscCall(PetscCalloc1(1, &s));
  s->strobe     = strobe;
  s->nev        = 8;
  s->circle_tol = 1e-2;
  /* the eigensolver's defaults, which its -stab_eps_* options may change */
  PetscCall(EPSCreate(PETSC_COMM_SELF, &s->eps));
  PetscCall(EPSSetOptionsPrefix(s->eps, "stab_"));
  PetscCall(EPSSetProblemType(s->eps, EPS_NHEP));
  PetscCall(EPSSetWhichEigenpairs(s->eps, EPS_LARGEST_MAGNITUDE));
  PetscCall(EPSSetTolerances(s->eps, 1e-8, 500));
  *stab = s;
  PetscFunctionReturn(0);
}

PetscErrorCode StabilitySetFromOptions(Stability s)
{
  PetscBool tangent_ok;

  PetscFunctionBeginUser;
  PetscCall(StrobeGetSize(s->strobe, &s->m));
  PetscOptionsBegin(PETSC_COMM_SELF, "stab_", "Floquet stability", "Stability");
  {
    Integrator in;
    PetscBool  ok;
    PetscCall(StrobeGetIntegrator(s->strobe, &in));
    PetscCall(IntegratorTangentSupported(in, &ok, NULL, 0));
    s->tangent = ok;
    s->dense   = ok; /* the whole monodromy as one block of the tangent: all multipliers, exact, cheaper than EPS */
    PetscCall(PetscOptionsBool("-tangent",
                               "Products of the monodromy by the map's tangent (exact; Rodas5P steps), or by central "
                               "frozen differences (-stab_tangent 0)",
                               "StrobeTangent", s->tangent, &s->tangent, NULL));
    tangent_ok = ok;
  }
  PetscCall(PetscOptionsBool("-dense",
                             "Dense monodromy matrix + LAPACK, all multipliers (default with the tangent, whose block "
                             "gives every column at once); 0: SLEPc EPS, the leading ones",
                             "", s->dense, &s->dense, NULL));
  PetscCall(OFOptionsReal("-circle_tol", "Warn when a multiplier is this close to the unit circle or to +1/-1 (> 0)",
                          "", s->circle_tol, &s->circle_tol, NULL));
  PetscOptionsEnd();
  PetscCheck(!s->tangent || tangent_ok, PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
             "-stab_tangent: the tangent differentiates Rodas5P steps (-integ_ts_type rodas5p): use -stab_tangent 0 "
             "with this integrator");
  PetscCheck(s->circle_tol > 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "-stab_circle_tol %g: must be > 0",
             (double)s->circle_tol);
  PetscCall(EPSSetDimensions(s->eps, PetscMin(s->nev, s->m), PETSC_DEFAULT, PETSC_DEFAULT));
  PetscCall(EPSSetFromOptions(s->eps));
  PetscFunctionReturn(0);
}

/* The monodromy's shell (the eigensolver's operator, set at every solve). Called by StabilitySolve if the program
   did not. */
PetscErrorCode StabilitySetUp(Stability s)
{
  PetscFunctionBeginUser;
  if (s->A) PetscFunctionReturn(0);
  PetscCheck(s->m > 0, PETSC_COMM_SELF, PETSC_ERR_ORDER, "call StabilitySetFromOptions() first");
  PetscCall(MatCreateShell(PETSC_COMM_SELF, s->m, s->m, s->m, s->m, s, &s->A));
  PetscCall(MatShellSetOperation(s->A, MATOP_MULT, (void (*)(void))MonodromyMult));
  PetscFunctionReturn(0);
}

/* Sort indices by decreasing modulus. */
static void SortByModulus(PetscInt k, PetscReal *re, PetscReal *im, PetscReal *err, PetscReal *vec, PetscInt m)
{
  for (PetscInt i = 1; i < k; i++)
    for (PetscInt j = i; j > 0 && PetscHypotReal(re[j], im[j]) > PetscHypotReal(re[j - 1], im[j - 1]) + 1e-15; j--) {
      PetscReal t;
      t = re[j], re[j] = re[j - 1], re[j - 1] = t;
      t = im[j], im[j] = im[j - 1], im[j - 1] = t;
      t = err[j], err[j] = err[j - 1], err[j - 1] = t;
      for (PetscInt c = 0; c < m; c++)
        t = vec[j * m + c], vec[j * m + c] = vec[(j - 1) * m + c], vec[(j - 1) * m + c] = t;
    }
}

static PetscErrorCode SolveDense(Stability s)
{
  const PetscInt m = s->m;
  PetscReal     *A, *e, *VR, *work, *col, *work2, h;
  PetscBLASInt   bm, lwork, info, one = 1;

  PetscFunctionBeginUser;
  PetscCall(StrobeGetDerivativeStep(s->strobe, &h));
  PetscCall(PetscMalloc6(m * m, &A, m, &e, m * m, &VR, 8 * m, &work, m, &col, m * m, &work2));
  if (s->tangent) { /* all columns as one block of the tangent: D F^p I */
    for (PetscInt j = 0; j < m * m; j++) VR[j] = 0;
    for (PetscInt j = 0; j < m; j++) VR[j * m + j] = 1;
    PetscCall(StrobeTangent(s->strobe, m, VR, A));
  } else
    for (PetscInt j = 0; j < m; j++) { /* column j of D F^p, stored column-major for LAPACK */
      PetscCall(PetscArrayzero(e, m));
      e[j] = 1;
      PetscCall(StrobeDerivativeStep(s->strobe, e, h, col));
      PetscCall(PetscArraycpy(&A[j * m], col, m));
    }
  PetscCall(PetscArraycpy(work2, A, m * m));
  PetscCall(PetscBLASIntCast(m, &bm));
  lwork = 8 * bm;
  s->k  = m;
  PetscCall(PetscFree4(s->re, s->im, s->err, s->vec));
  PetscCall(PetscMalloc4(m, &s->re, m, &s->im, m, &s->err, m * m, &s->vec));
  PetscCallBLAS("LAPACKgeev",
                LAPACKgeev_("N", "V", &bm, A, &bm, s->re, s->im, NULL, &one, VR, &bm, work, &lwork, &info));
  PetscCheck(!info, PETSC_COMM_SELF, PETSC_ERR_LIB, "LAPACK geev failed with info %d", (int)info);
  PetscCall(PetscArraycpy(s->vec, VR, m * m));
  /* the relative residual |A z - lambda z| / |lambda z| of each eigenpair against the assembled matrix (work2), as
     EPS reports its own: the eigensolver's accuracy; the columns' is fd_accuracy's */
  for (PetscInt i = 0; i < m; i++) {
    const PetscBool pair = (PetscBool)(s->im[i] != 0 && i + 1 < m);
    const PetscReal lr = s->re[i], li = s->im[i];
    const PetscReal *zr = &VR[i * m], *zi = pair ? &VR[(i + 1) * m] : NULL;
    PetscReal        num = 0, den = 0;
    for (PetscInt r = 0; r < m; r++) {
      PetscReal ar = 0, ai = 0;
      for (PetscInt c = 0; c < m; c++) {
        ar += work2[c * m + r] * zr[c];
        if (pair) ai += work2[c * m + r] * zi[c];
      }
      if (pair) {
        const PetscReal er = ar - (lr * zr[r] - li * zi[r]), ei = ai - (lr * zi[r] + li * zr[r]);
        num += er * er + ei * ei;
        den += (lr * lr + li * li) * (zr[r] * zr[r] + zi[r] * zi[r]);
      } else {
        num += (ar - lr * zr[r]) * (ar - lr * zr[r]);
        den += lr * lr * zr[r] * zr[r];
      }
    }
    s->err[i] = den > 0 ? PetscSqrtReal(num / den) : 0;
    if (pair) s->err[i + 1] = s->err[i], i++;
  }
  PetscCall(PetscFree6(A, e, VR, work, col, work2));
  PetscFunctionReturn(0);
}

static PetscErrorCode SolveEPS(Stability s)
{
  Vec      xr, xi;
  PetscInt nconv;

  PetscFunctionBeginUser;
  /* The shell operator is the same object at every point of a branch, but its action (the recorded map at the new
     x and mu) is not: an EPS that has solved once returns its old eigenpairs from EPSSolve unless its operators
     are set again, which resets it (test cont_stab_eps: SLEPc and dense multipliers agree at every point). */
  PetscCall(EPSSetOperators(s->eps, s->A, NULL));
  PetscCall(EPSSolve(s->eps));
  PetscCall(EPSGetConverged(s->eps, &nconv));
  s->k = nconv;
  PetscCall(PetscFree4(s->re, s->im, s->err, s->vec));
  PetscCall(PetscMalloc4(nconv, &s->re, nconv, &s->im, nconv, &s->err, nconv * s->m, &s->vec));
  PetscCall(MatCreateVecs(s->A, &xr, &xi));
  for (PetscInt i = 0; i < nconv; i++) {
    PetscScalar        kr, ki;
    const PetscScalar *a;
    PetscCall(EPSGetEigenpair(s->eps, i, &kr, &ki, xr, xi));
    PetscCall(EPSComputeError(s->eps, i, EPS_ERROR_RELATIVE, &s->err[i]));
    s->re[i] = kr;
    s->im[i] = ki;
    PetscCall(VecGetArrayRead(xr, &a));
    PetscCall(PetscArraycpy(&s->vec[i * s->m], a, s->m));
    PetscCall(VecRestoreArrayRead(xr, &a));
  }
  PetscCall(VecDestroy(&xr));
  PetscCall(VecDestroy(&xi));
  PetscFunctionReturn(0);
}

/* In planar shape unknowns (positions relative to bead 0) an orbit whose rotated copies are orbits too (the straight
   orbit: a rigid rod returns at any angle) has the exact multiplier 1 of the rigid rotation, whose rounding can put it
   just outside the unit circle. It is the real multiplier within -stab_circle_tol of 1 whose eigenvector is parallel
   (|cos| > 0.99) to the rotation generator z x x of the orbit; it is reported and not counted as unstable. Buckled
   orbits have no such mode (the shear selects their orientation). Curvature unknowns have no orientation. */
static PetscErrorCode FindRotation(Stability s, Vec X)
{
  StrobeSpace        space;
  Integrator         in;
  Filament           fil;
  PetscInt           dim;
  const PetscScalar *x;
  PetscReal          gg = 0;

  PetscFunctionBeginUser;
  s->neutral = -1;
  PetscCall(StrobeGetSpace(s->strobe, &space));
  PetscCall(StrobeGetIntegrator(s->strobe, &in));
  PetscCall(IntegratorGetFilament(in, &fil));
  PetscCall(FilamentGetBeads(fil, NULL, &dim));
  if (space != STROBE_SPACE_SHAPE || dim != 2) PetscFunctionReturn(0);
  PetscCall(VecGetArrayRead(X, &x));
  for (PetscInt j = 0; j < s->m; j++) gg += x[j] * x[j];
  for (PetscInt i = 0; i < s->k && gg > 0; i++) {
    const PetscReal *v = &s->vec[i * s->m];
    PetscReal        vg = 0, vv = 0;
    if (s->im[i] != 0 || PetscAbsReal(s->re[i] - 1) > s->circle_tol) continue;
    for (PetscInt j = 0; j < s->m; j += 2) { /* generator (-x_y, x_x) per bead; |g| = |x| */
      vg += -v[j] * x[j + 1] + v[j + 1] * x[j];
      vv += v[j] * v[j] + v[j + 1] * v[j + 1];
    }
    if (vv > 0 && PetscAbsReal(vg) / PetscSqrtReal(vv * gg) > 0.99) {
      s->neutral     = i;
      s->neutral_cos = PetscAbsReal(vg) / PetscSqrtReal(vv * gg);
      break;
    }
  }
  PetscCall(VecRestoreArrayRead(X, &x));
  PetscFunctionReturn(0);
}

PetscErrorCode StabilitySolve(Stability s, Vec X)
{
  const PetscScalar *x;
  PetscLogDouble     t0, t1;
  StrobeSpace        space;

  PetscFunctionBeginUser;
  PetscCall(StabilitySetUp(s));
  PetscCall(PetscTime(&t0));
  /* The curvature space restarts every map with unstrained bonds (bond lengths a). Where the filament's bonds are
     strained at the strobe time that map is not the filament's and its multipliers differ from the filament's
     (N = 16: 5 % at strain 0.1; N = 32: 0.3 % at 1e-3; test orbit_floquet_free). So in curvature space the
     record at x is made by an explicit map, whose end state gives the strain the map discards. The same map gives
     the turn it discards: every map restarts along -init_angle, so a curvature fixed point that returns turned is
     not a periodic orbit of the filament, whose orientation drifts, and its multipliers are the reset map's. They
     can differ from the filament's in kind: N = 64, sigma 0.5, mu 6.44e5, p = 2 (turn 3.1e-2 rad) has one at
     -1.49 here, while the orbit of the same attractor in shape space (turn 4e-12) has all inside, the largest 0.93
     (bench/RESULTS.md). The straight orbit returns unturned to rounding. */
  PetscCall(StrobeGetSpace(s->strobe, &space));
  s->end_strain = -1;
  PetscCall(VecGetArrayRead(X, &x));
  if (space == STROBE_SPACE_CURVATURE) {
    Integrator       in;
    Filament         fil;
    const PetscReal *R1;
    PetscReal       *y;
    PetscCall(PetscMalloc1(s->m, &y));
    PetscCall(StrobeApply(s->strobe, x, y));
    PetscCall(PetscFree(y));
    PetscCall(StrobeGetEndPositions(s->strobe, &R1));
    PetscCall(StrobeGetIntegrator(s->strobe, &in));
    PetscCall(IntegratorGetFilament(in, &fil));
    PetscCall(FilamentBondStrain(fil, R1, &s->end_strain));
    PetscCall(StrobeGetTurn(s->strobe, &s->end_turn));
  } else PetscCall(StrobeRecordAt(s->strobe, x));
  PetscCall(VecRestoreArrayRead(X, &x));
  if (s->dense) PetscCall(SolveDense(s));
  else PetscCall(SolveEPS(s));
  SortByModulus(s->k, s->re, s->im, s->err, s->vec, s->m);
  PetscCall(FindRotation(s, X));
  s->nunstable = 0;
  for (PetscInt i = 0; i < s->k; i++)
    if (i != s->neutral && PetscHypotReal(s->re[i], s->im[i]) > 1) s->nunstable++;
  /* accuracy the map allows: the leading direction differentiated with steps h and 4h (O(h^2) truncation) */
  if (s->k > 0) {
    PetscReal *d1, *d2, diff = 0, nrm = 0, h;
    PetscCall(PetscMalloc2(s->m, &d1, s->m, &d2));
    PetscCall(StrobeGetDerivativeStep(s->strobe, &h));
    if (s->tangent) PetscCall(StrobeTangent(s->strobe, 1, s->vec, d1));
    else PetscCall(StrobeDerivativeStep(s->strobe, s->vec, h, d1));
    PetscCall(StrobeDerivativeStep(s->strobe, s->vec, s->tangent ? h : 4 * h, d2));
    for (PetscInt c = 0; c < s->m; c++) {
      diff = PetscMax(diff, PetscAbsReal(d1[c] - d2[c]));
      nrm  = PetscMax(nrm, PetscAbsReal(d1[c]));
    }
    /* the tangent against an independent path, the central difference at h (its truncation and rounding bound the
       agreement); or Richardson's estimate of the difference's own error from h and 4h */
    s->fd_accuracy = diff / PetscMax(nrm, PETSC_SMALL) / (s->tangent ? 1 : 15);
    PetscCall(PetscFree2(d1, d2));
  }
  PetscCall(PetscTime(&t1));
  s->wall   = t1 - t0;
  s->solved = PETSC_TRUE;
  PetscFunctionReturn(0);
}

PetscErrorCode StabilityGetMultipliers(Stability s, PetscInt *k, const PetscReal **re, const PetscReal **im,
                                       const PetscReal **err)
{
  PetscFunctionBeginUser;
  if (k) *k = s->k;
  if (re) *re = s->re;
  if (im) *im = s->im;
  if (err) *err = s->err;
  PetscFunctionReturn(0);
}

/* The real eigenvector of multiplier i (its real part for a complex pair), m values. */
PetscErrorCode StabilityGetVector(Stability s, PetscInt i, const PetscReal **v)
{
  PetscFunctionBeginUser;
  PetscCheck(s->solved && i >= 0 && i < s->k, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "StabilityGetVector(): multiplier %" PetscInt_FMT " of %" PetscInt_FMT, i, s->k);
  *v = &s->vec[i * s->m];
  PetscFunctionReturn(0);
}

PetscErrorCode StabilityGetUnstableCount(Stability s, PetscInt *n)
{
  PetscFunctionBeginUser;
  *n = s->nunstable;
  PetscFunctionReturn(0);
}

PetscErrorCode StabilityView(Stability s, PetscViewer v)
{
  PetscInt    ip = -1, im1 = -1, show;
  PetscReal   dp = PETSC_MAX_REAL, dm = PETSC_MAX_REAL, lead;
  StrobeSpace space;

  PetscFunctionBeginUser;
  if (!s || !s->solved) PetscFunctionReturn(0);
  PetscCall(StrobeGetSpace(s->strobe, &space));
  lead = 0; /* the largest modulus besides the rigid rotation's */
  for (PetscInt i = 0; i < s->k; i++)
    if (i != s->neutral) lead = PetscMax(lead, PetscHypotReal(s->re[i], s->im[i]));
  PetscCall(PetscViewerASCIIPrintf(
      v, "Floquet multipliers (%s%s, %s space%s, %.2f s):\n", s->dense ? "dense monodromy + LAPACK" : "SLEPc EPS",
      s->tangent ? " on the map's tangent" : " on central differences", StrobeSpaces[space],
      space == STROBE_SPACE_SHAPE ? "; translations removed by fixing bead 0" : "", (double)s->wall));
  show = PetscMin(s->k, 10);
  for (PetscInt i = 0; i < show; i++) {
    const PetscReal mod = PetscHypotReal(s->re[i], s->im[i]), arg = PetscAtan2Real(s->im[i], s->re[i]);
    PetscCall(PetscViewerASCIIPrintf(v, "  %2" PetscInt_FMT ": %+.6e %+.6ei  |m| %.6e  arg %+.4f  %s  residual %.1e\n",
                                     i, (double)s->re[i], (double)s->im[i], (double)mod, (double)arg,
                                     s->im[i] != 0 ? "complex" : "real", (double)s->err[i]));
  }
  for (PetscInt i = 0; i < s->k; i++) {
    const PetscReal d1 = PetscHypotReal(s->re[i] - 1, s->im[i]), d2 = PetscHypotReal(s->re[i] + 1, s->im[i]);
    if (i == s->neutral) continue;
    if (d1 < dp) dp = d1, ip = i;
    if (d2 < dm) dm = d2, im1 = i;
  }
  if (s->neutral >= 0)
    PetscCall(PetscViewerASCIIPrintf(v,
                                     "  multiplier %" PetscInt_FMT
                                     " (%+.9f) is the rigid rotation (|cos| with the rotation generator %.6f): rotated "
                                     "copies of this orbit are orbits too, so it is neutral and not counted\n",
                                     s->neutral, (double)s->re[s->neutral], (double)s->neutral_cos));
  PetscCall(PetscViewerASCIIPrintf(
      v, "  %" PetscInt_FMT " multiplier(s) outside the unit circle%s: %s (leading |m| = %.6e)\n", s->nunstable,
      s->neutral >= 0 ? " besides the rotation's" : "", s->nunstable ? "UNSTABLE" : "STABLE", (double)lead));
  if (ip >= 0)
    PetscCall(PetscViewerASCIIPrintf(v, "  nearest +1: %+.6e%+.6ei (distance %.2e)%s\n", (double)s->re[ip],
                                     (double)s->im[ip], (double)dp,
                                     dp < s->circle_tol ? "  WARNING: a fold or branch point is near" : ""));
  if (im1 >= 0)
    PetscCall(PetscViewerASCIIPrintf(v, "  nearest -1: %+.6e%+.6ei (distance %.2e)%s\n", (double)s->re[im1],
                                     (double)s->im[im1], (double)dm,
                                     dm < s->circle_tol ? "  WARNING: a period doubling is near" : ""));
  if (PetscAbsReal(lead - 1) < s->circle_tol)
    PetscCall(PetscViewerASCIIPrintf(
        v, "  WARNING: the leading multiplier is within %g of the unit circle: stability is marginal\n",
        (double)s->circle_tol));
  if (s->tangent)
    PetscCall(PetscViewerASCIIPrintf(v,
                                     "  D F^p by the map's tangent; against a central difference of the map along the "
                                     "leading vector: %.1e relative\n",
                                     (double)s->fd_accuracy));
  else
    PetscCall(PetscViewerASCIIPrintf(v, "  accuracy of D F^p from the map (Richardson h vs 4h): %.1e relative\n",
                                     (double)s->fd_accuracy));
  if (s->end_strain >= 0)
    PetscCall(PetscViewerASCIIPrintf(
        v, "  max bond strain at the strobe time: %.1e (the curvature space restarts every map unstrained)%s\n",
        (double)s->end_strain,
        s->end_strain > 1e-4 ? "\n  WARNING: the bonds are strained at the strobe time, so the curvature-space map is "
                               "not the filament's and these multipliers can be off (N = 32: 0.3 % at strain 1e-3; N = "
                               "16: 5 % at 0.1): use -orbit_space shape for stability"
                             : ""));
  if (s->end_strain >= 0) {
    PetscCall(PetscViewerASCIIPrintf(v,
                                     "  turn of the end-to-end vector over the map: %+.3e rad (the curvature space "
                                     "restarts every map along -init_angle)\n",
                                     (double)s->end_turn));
    if (PetscAbsReal(s->end_turn) > STAB_TURN_TOL)
      PetscCall(PetscViewerASCIIPrintf(
          v,
          "  WARNING: the orbit returns turned by more than %g rad: it is a fixed point of the curvature map, which "
          "resets the orientation every map, not a periodic orbit of the filament, whose orientation drifts by about "
          "that much a map. These multipliers are the reset map's and can differ from the filament's in kind (N = 64, "
          "sigma 0.5, mu 6.44e5, p = 2: -1.49 here, all inside the unit circle in shape space): for the filament's "
          "stability solve with -orbit_space shape\n",
          (double)STAB_TURN_TOL));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode StabilityWrite(Stability s, IOFile f)
{
  PetscReal *mult;

  PetscFunctionBeginUser;
  if (!s->solved || !s->k) PetscFunctionReturn(0);
  PetscCall(PetscMalloc1(2 * s->k, &mult));
  for (PetscInt i = 0; i < s->k; i++) {
    mult[2 * i]     = s->re[i];
    mult[2 * i + 1] = s->im[i];
  }
  PetscCall(IOWriteTable(f, "/floquet", "multipliers", s->k, 2, 1, mult));
  PetscCall(IOWriteTable(f, "/floquet", "residuals", s->k, 1, 1, s->err));
  PetscCall(IOWriteTable(f, "/floquet", "vectors", s->k, s->m, 1, s->vec));
  PetscCall(IOWriteAttributeInt(f, "/floquet", "unstable", s->nunstable));
  PetscCall(IOWriteAttributeInt(f, "/floquet", "neutral", s->neutral));
  PetscCall(IOWriteAttributeString(f, "/floquet", "method", s->dense ? "dense" : "slepc"));
  PetscCall(IOWriteAttributeReal(f, "/floquet", "derivative_accuracy", s->fd_accuracy));
  PetscCall(IOWriteAttributeReal(f, "/floquet", "wall_time", s->wall));
  if (s->end_strain >= 0) PetscCall(IOWriteAttributeReal(f, "/floquet", "map_turn", s->end_turn));
  PetscCall(PetscFree(mult));
  PetscFunctionReturn(0);
}

PetscErrorCode StabilityDestroy(Stability *stab)
{
  Stability s = *stab;

  PetscFunctionBeginUser;
  if (!s) PetscFunctionReturn(0);
  PetscCall(EPSDestroy(&s->eps));
  PetscCall(MatDestroy(&s->A));
  PetscCall(PetscFree4(s->re, s->im, s->err, s->vec));
  PetscCall(PetscFree(s));
  *stab = NULL;
  PetscFunctionReturn(0);
}

/* Special points of a branch: which ones lie between two neighbouring points (folds from the tangent; branch points,
   period doublings and Neimark-Sacker points from the multipliers), their location by regula falsi on a test
   function, and whether a branch runs onto one computed already. */
#include <private/continuationimpl.h>

/* The ranking key of multiplier i for a test of this type (larger first): the value (BP), minus the value (PD), the
   modulus of a pair, taken once by its member with im > 0 (NS); false where the multiplier is not of that kind */
static PetscBool RankKey(const ContinuationPoint *pt, ContinuationPointType type, PetscInt i, PetscReal *key)
{
  const PetscReal re = pt->mult[2 * i], im = pt->mult[2 * i + 1];

  if (type == CONT_POINT_NS) *key = PetscHypotReal(re, im);
  else *key = type == CONT_POINT_BP ? re : -re;
  return (PetscBool)(type == CONT_POINT_NS ? im > 0 : im == 0);
}

/* The critical multiplier of a test, the one that crosses between the bracket's ends: for BP the real multiplier of
   rank `rank` by decreasing value, for PD by increasing value, for NS the complex pair of that rank by decreasing
   modulus (0: the largest), where rank is the number beyond +1 (BP), beyond -1 (PD) or of pairs outside the circle
   (NS) at the end with fewer of them. ("The multiplier nearest the crossing" can be a different one at each end when
   another stays just beyond it: on the N = 32 diagram's straight branch it gave an NS test function of the same sign
   at both ends, and a locator that ran to a point 0.27 off the circle; on its buckled branch a BP bracket with 1.047
   and 1.042 at the ends.) g is the signed test function, idx the multiplier (-1: none of that kind). */
static void TestFunction(const ContinuationPoint *pt, ContinuationPointType type, PetscInt rank, PetscReal *g,
                         PetscInt *idx)
{
  *idx = -1;
  *g   = 0;
  for (PetscInt i = 0; i < pt->nmult; i++) {
    PetscReal ki, kj;
    PetscInt  before = 0; /* multipliers of the same kind ranked before this one (ties by index) */
    if (!RankKey(pt, type, i, &ki)) continue;
    for (PetscInt j = 0; j < pt->nmult; j++)
      if (j != i && RankKey(pt, type, j, &kj)) before += (kj > ki || (kj == ki && j < i));
    if (before != rank) continue;
    *g   = type == CONT_POINT_PD ? 1 - ki : ki - 1; /* |m| - 1 (NS), m - 1 (BP), m + 1 (PD) */
    *idx = i;
    return;
  }
}

static void Counts(const ContinuationPoint *pt, PetscInt *np, PetscInt *nm, PetscInt *nc)
{
  *np = *nm = *nc = 0;
  for (PetscInt i = 0; i < pt->nmult; i++) {
    const PetscReal re = pt->mult[2 * i], im = pt->mult[2 * i + 1];
    if (im == 0 && re > 1) (*np)++;
    else if (im == 0 && re < -1) (*nm)++;
    else if (im != 0 && PetscHypotReal(re, im) > 1) (*nc)++;
  }
}

/* Which special points lie between two neighbouring points of a branch, from the tangent's turn (fold) and the
   multipliers (p0, p1 NULL or without multipliers: folds only). A real multiplier crossing +1 (BP) or -1 (PD) changes
   the parity of the count of real multipliers beyond it; a complex pair crossing the circle (NS) changes the count of
   complex multipliers outside by 2 and the total outside by 2. A pair that meets the real axis outside the circle and
   splits into two reals (or the reverse) moves 2 between the counts with the total and both parities kept: no
   bifurcation. Anything else that changes the complex count is reported as NS, also in one step with a BP or PD
   (on the straight branch at N = 32 a real multiplier came back in through +1 and a pair went out within one step);
   the locator then finds out from its test function (no sign change: not located). At a fold the +1 crossing is the
   fold's own, not a branch point. */
PetscErrorCode ContinuationCrossings(const ContinuationPoint *p0, const ContinuationPoint *p1, PetscBool fold,
                                     PetscBool has[])
{
  PetscFunctionBeginUser;
  for (PetscInt k = 0; k <= CONT_POINT_NS; k++) has[k] = PETSC_FALSE;
  has[CONT_POINT_FOLD] = fold;
  if (p0 && p1 && p0->nmult && p1->nmult) {
    PetscInt  np0, nm0, nc0, np1, nm1, nc1;
    PetscBool collision;
    Counts(p0, &np0, &nm0, &nc0);
    Counts(p1, &np1, &nm1, &nc1);
    collision = (PetscBool)((np0 - np1) % 2 == 0 && (nm0 - nm1) % 2 == 0 && np0 + nm0 + nc0 == np1 + nm1 + nc1);
    has[CONT_POINT_BP] = (PetscBool)(!fold && (np0 - np1) % 2);
    has[CONT_POINT_PD] = (PetscBool)((nm0 - nm1) % 2 != 0);
    has[CONT_POINT_NS] = (PetscBool)(nc0 != nc1 && !collision);
  }
  PetscFunctionReturn(0);
}

/* Whether the change of the multipliers between two neighbouring points is at most one event: nothing, a real through
   +1 (BP or fold) or -1 (PD), a complex pair through the circle (NS), or a pair meeting the real axis outside it
   (collision: 2 moved between the complex and a real count, none across the circle). Anything else needs a shorter
   step to be resolved. */
PetscErrorCode ContinuationStepResolved(const ContinuationPoint *p0, const ContinuationPoint *p1, PetscBool *one)
{
  PetscInt np0, nm0, nc0, np1, nm1, nc1, dp, dm, dc;

  PetscFunctionBeginUser;
  *one = PETSC_TRUE;
  if (!p0 || !p1 || !p0->nmult || !p1->nmult) PetscFunctionReturn(0);
  Counts(p0, &np0, &nm0, &nc0);
  Counts(p1, &np1, &nm1, &nc1);
  dp = np1 - np0, dm = nm1 - nm0, dc = nc1 - nc0;
  if (dc == 0 && PetscAbsInt(dp) + PetscAbsInt(dm) <= 1) PetscFunctionReturn(0); /* nothing, BP/fold, PD */
  if (dp == 0 && dm == 0 && PetscAbsInt(dc) == 2) PetscFunctionReturn(0);        /* NS */
  if (PetscAbsInt(dc) == 2 && dp + dm + dc == 0 && (dp == 0 || dm == 0)) PetscFunctionReturn(0); /* collision */
  *one = PETSC_FALSE;
  PetscFunctionReturn(0);
}

/* The test function of a crossing of the given type (BP, PD, NS) between p0 and p1, evaluated at pt (p0, p1 or a
   point between): what the locator drives to 0. idx: the critical multiplier of pt (-1: none). */
PetscErrorCode ContinuationTestFunction(const ContinuationPoint *p0, const ContinuationPoint *p1,
                                        const ContinuationPoint *pt, ContinuationPointType type, PetscReal *g,
                                        PetscInt *idx)
{
  PetscInt np0, nm0, nc0, np1, nm1, nc1, rank;

  PetscFunctionBeginUser;
  Counts(p0, &np0, &nm0, &nc0);
  Counts(p1, &np1, &nm1, &nc1);
  rank = type == CONT_POINT_NS ? PetscMin(nc0, nc1) / 2
                               : (type == CONT_POINT_BP ? PetscMin(np0, np1) : PetscMin(nm0, nm1));
  TestFunction(pt, type, rank, g, idx);
  PetscFunctionReturn(0);
}

/* Regula falsi (Illinois) along the arclength from point 0 (y0, t0) towards point 1 at s1 on the test function of
   the given type; every trial is a corrected orbit with its multipliers (and tangent, for folds). */
PetscErrorCode ContLocate(Continuation c, ContinuationPointType type, const PetscReal y0[], const PetscReal t0[],
                          const ContinuationPoint *p0, PetscReal s1, const ContinuationPoint *p1, const PetscReal t1[],
                          const PetscReal d[], const PetscReal b[])
{
  PetscReal         slo = 0, shi = s1, glo, ghi, g = 0, *y, *t, *v, *yb, *tb, snext = -1;
  PetscInt          idx, side = 0, its = 0;
  ContinuationPoint pt = {0}, best = {0};
  PetscBool         ok = PETSC_FALSE, have = PETSC_FALSE;

  PetscFunctionBeginUser;
  PetscCall(PetscMalloc5(c->m + 1, &y, c->m + 1, &t, c->m, &v, c->m + 1, &yb, c->m + 1, &tb));
  if (type == CONT_POINT_FOLD) glo = t0[c->m], ghi = t1[c->m];
  else {
    PetscCall(ContinuationTestFunction(p0, p1, p0, type, &glo, &idx));
    PetscCall(ContinuationTestFunction(p0, p1, p1, type, &ghi, &idx));
    if ((glo > 0) == (ghi > 0) || idx < 0) { /* the counts changed, the test function did not: nothing to locate */
      if (c->monitor)
        PetscCall(PetscPrintf(PETSC_COMM_SELF,
                              "  cont: the multiplier counts between mu = %.6e and %.6e suggest a %s, but its test "
                              "function keeps its sign (%.3e, %.3e): not located\n",
                              (double)p0->mu, (double)p1->mu, ContinuationPointTypes[type], (double)glo, (double)ghi));
      PetscCall(PetscFree5(y, t, v, yb, tb));
      PetscFunctionReturn(0);
    }
  }
  /* one line per trial under -cont_monitor: at N = 256 a trial (corrector and multipliers) takes 10-30 minutes */
  if (c->monitor)
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "  cont: locating the %s between mu = %.6e and %.6e (test function %.3e, %.3e)\n",
                          ContinuationPointTypes[type], (double)p0->mu, (double)p1->mu, (double)glo, (double)ghi));
  for (PetscInt it = 0, bad = 0; it < 12; it++) {
    PetscReal s = snext >= 0 ? snext : shi - ghi * (shi - slo) / (ghi - glo);
    snext       = -1;
    if (!(s > PetscMin(slo, shi) && s < PetscMax(slo, shi))) s = 0.5 * (slo + shi);
    const char *why = NULL;
    PetscCall(ContCorrect(c, y0, d, s, b, c->max_corr, y, &its, &ok));
    if (!ok) why = c->refusal;
    if (ok) PetscCall(ContTangent(c, y, t0, t, &ok));
    if (!ok && !why) why = "the tangent solve failed";
    /* a trial on another branch (at a branch point both meet): its tangent has turned away; retry nearer point 0 */
    if (ok && WDot(c, t, t0) < c->min_cos) ok = PETSC_FALSE, why = "its tangent turned away (another branch)";
    if (!ok) {
      if (c->monitor)
        PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont:   trial %" PetscInt_FMT " at mu = %.6e refused: %s\n", it,
                              (double)PetscExpReal(y[c->m]), why[0] ? why : "the corrector failed"));
      if (++bad > 3) break;
      snext = 0.5 * (slo + s);
      continue;
    }
    PetscCall(ContEvaluate(c, y, &pt));
    pt.newton = its;
    pt.type   = type;
    if (type == CONT_POINT_FOLD) g = t[c->m];
    else {
      PetscCall(ContinuationTestFunction(p0, p1, &pt, type, &g, &idx));
      if (idx < 0) break;
    }
    if (c->monitor)
      PetscCall(PetscPrintf(PETSC_COMM_SELF,
                            "  cont:   trial %" PetscInt_FMT " at mu = %.6e: test function %.3e"
                            " (Newton %" PetscInt_FMT ")\n",
                            it, (double)pt.mu, (double)g, its));
    if (!have || PetscAbsReal(g) < PetscAbsReal(best.test)) { /* keep the best trial, with its critical vector */
      have      = PETSC_TRUE;
      best      = pt;
      best.test = g;
      PetscCall(PetscArraycpy(yb, y, c->m + 1));
      PetscCall(PetscArraycpy(tb, t, c->m + 1));
      PetscCall(PetscArrayzero(v, c->m));
      if (type == CONT_POINT_FOLD) {
        for (PetscInt k = 0; k < c->m; k++) v[k] = t[k];
      } else if (c->stab_on) { /* the eigenvector of the critical multiplier (real part for a complex pair) */
        const PetscReal *vec;
        PetscCall(StabilityGetVector(c->br[c->cur].stab, idx, &vec));
        PetscCall(PetscArraycpy(v, vec, c->m));
      }
    }
    if (PetscAbsReal(g) <= c->loc_tol || PetscAbsReal(shi - slo) < 1e-8 * PetscAbsReal(s1)) break;
    if ((g > 0) == (glo > 0)) {
      slo = s, glo = g;
      if (side == -1) ghi /= 2;
      side = -1;
    } else {
      shi = s, ghi = g;
      if (side == 1) glo /= 2;
      side = 1;
    }
  }
  if (have) {
    pt    = best;
    pt.ds = 0;
    /* the locator stopped (refused trials or 12 of them) short of its tolerance */
    if (c->monitor && PetscAbsReal(best.test) > c->loc_tol)
      PetscCall(PetscPrintf(PETSC_COMM_SELF,
                            "  cont: the %s is located only to a test function of %.2e (-cont_locate_tol %g): the best "
                            "of the trials is kept\n",
                            ContinuationPointTypes[type], (double)PetscAbsReal(best.test), (double)c->loc_tol));
    PetscCall(PetscArraycpy(y, yb, c->m + 1));
    PetscCall(PetscArraycpy(t, tb, c->m + 1));
    PetscCall(ContAppendPoint(c, &pt, y, t, v));
    if (c->do_switch && (type == CONT_POINT_PD || type == CONT_POINT_BP) && c->nstarts < c->max_branches)
      PetscCall(ContQueueSwitch(c, type, y, t, v));
  } else
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "  cont: a %s between mu = %g and %g could not be located (corrector failed or the "
                          "multiplier left the computed set)\n",
                          ContinuationPointTypes[type], (double)p0->mu, (double)p1->mu));
  PetscCall(PetscFree5(y, t, v, yb, tb));
  PetscFunctionReturn(0);
}

/* Whether y (unit tangent t) lies on the segment from (xa, la) to (xb, lb): within 2 % of its length (W-norm) and
   parallel to it (|cos| >= 0.9: a branch that only crosses another, at a branch point, goes on). a, ab: work, m + 1. */
static PetscBool OnSegment(Continuation c, const PetscReal y[], const PetscReal t[], const PetscReal xa[], PetscReal la,
                           const PetscReal xb[], PetscReal lb, PetscReal a[], PetscReal ab[])
{
  const PetscInt m = c->m;
  PetscReal      l2, u;

  for (PetscInt k = 0; k < m; k++) a[k] = y[k] - xa[k], ab[k] = xb[k] - xa[k];
  a[m]  = y[m] - la;
  ab[m] = lb - la;
  l2    = WDot(c, ab, ab);
  if (l2 <= 0) return PETSC_FALSE;
  u = PetscMin(PetscMax(WDot(c, a, ab) / l2, 0), 1);
  for (PetscInt k = 0; k <= m; k++) a[k] -= u * ab[k];
  return (PetscBool)(WDot(c, a, a) <= PetscSqr(0.02) * l2 &&
                     PetscAbsReal(WDot(c, t, ab)) >= 0.9 * PetscSqrtReal(l2 * WDot(c, t, t)));
}

/* Whether the point y with unit tangent t runs along a branch of the same period and map computed earlier: in this
   run (another label; when run is set) or in a -cont_known file. A branch switched onto at one branch point often
   comes back through another (the buckled branch that leaves the straight one at one branch point and returns
   through the next): it would then re-trace the other's points. *seg: the segment's first point (-1: none), *file:
   the -cont_known file it is in (-1: this run). */
PetscErrorCode ContJoinsBranch(Continuation c, const PetscReal y[], const PetscReal t[], PetscInt period, PetscInt legs,
                               PetscBool run, PetscInt *seg, PetscInt *file)
{
  const PetscInt m = c->m;
  PetscReal     *a, *ab;

  PetscFunctionBeginUser;
  *seg = *file = -1;
  PetscCall(PetscMalloc2(m + 1, &a, m + 1, &ab));
  for (PetscInt i = 0; run && i + 1 < c->npts && *seg < 0; i++) {
    const ContinuationPoint *p = &c->pts[i], *q = &c->pts[i + 1];
    if (p->branch == c->label || q->branch != p->branch || p->period != period || p->legs != legs) continue;
    if (OnSegment(c, y, t, &c->pts_x[i * m], PetscLogReal(p->mu), &c->pts_x[(i + 1) * m], PetscLogReal(q->mu), a, ab))
      *seg = i;
  }
  for (PetscInt i = 0; i + 1 < c->nknown && *seg < 0; i++) {
    const PetscReal *p = &c->known_pts[5 * i], *q = &c->known_pts[5 * (i + 1)];
    if (p[0] != q[0] || p[1] != q[1] || (PetscInt)p[2] != period || (PetscInt)p[3] != legs) continue;
    if (OnSegment(c, y, t, &c->known_x[i * m], p[4], &c->known_x[(i + 1) * m], q[4], a, ab))
      *seg = i, *file = (PetscInt)p[0];
  }
  PetscCall(PetscFree2(a, ab));
  PetscFunctionReturn(0);
}

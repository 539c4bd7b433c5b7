/* Branch switching at branch points and period doublings: the direction off the located point, the queued start,
   the period-2p map of a doubled branch and the first step along the new branch. */
#include <private/continuationimpl.h>

/* The second null vector (z, 1) of [D F^p - I, dF/dlambda] at a branch point y, with z W-orthogonal to the +1
   eigenvector v: [D F^p - I, v; v^T W, 0] (z, nu) = (-dF/dlambda, 0), a bordered system that stays regular at the
   point where the one with border e_lambda (ContTangent) is singular (z is fixed there only up to multiples of v, and
   GMRES returns any of them). The shell Jacobian is reused with v in the column of dF/dlambda. */
static PetscErrorCode SecondNullVector(Continuation c, const PetscReal y[], const PetscReal v[], PetscReal zd[],
                                       PetscBool *ok)
{
  KSPConvergedReason reason;
  const PetscScalar *z;
  PetscScalar       *e;
  PetscReal         *dfdlambda_y;
  Newton             newton;
  SNES               snes;

  PetscFunctionBeginUser;
  PetscCall(ContLinearize(c, y));
  PetscCall(PetscMalloc1(c->m, &dfdlambda_y));
  PetscCall(PetscArraycpy(dfdlambda_y, c->dfdlambda, c->m));
  PetscCall(PetscArraycpy(c->dfdlambda, v, c->m));
  for (PetscInt k = 0; k < c->m; k++) c->border[k] = v[k];
  c->border[c->m] = 0;
  PetscCall(VecGetArrayWrite(c->E, &e));
  for (PetscInt k = 0; k < c->m; k++) e[k] = -dfdlambda_y[k];
  e[c->m] = 0;
  PetscCall(VecRestoreArrayWrite(c->E, &e));
  PetscCall(ContGetNewton(c, &newton));
  PetscCall(NewtonSolveLinear(newton, c->E, c->Z, PETSC_FALSE, &reason));
  PetscCall(PetscArraycpy(c->dfdlambda, dfdlambda_y, c->m)); /* the linearisation at y is dF/dlambda's again */
  PetscCall(PetscFree(dfdlambda_y));
  *ok = (PetscBool)(reason > 0);
  if (!*ok) {
    PetscCall(NewtonGetSNES(newton, &snes));
    PetscCall(PetscInfo(snes, "second null vector solve failed at mu = %g: %s\n", (double)PetscExpReal(y[c->m]),
                        KSPConvergedReasons[reason]));
    PetscFunctionReturn(0);
  }
  PetscCall(VecGetArrayRead(c->Z, &z));
  for (PetscInt k = 0; k < c->m; k++) zd[k] = z[k];
  zd[c->m] = 1;
  PetscCall(VecRestoreArrayRead(c->Z, &z));
  PetscFunctionReturn(0);
}

/* Queues the branch that leaves the located point y (tangent t of the branch it is on, critical vector v) of type BP
   or PD, as the next start: from ContLocate(), or from a restart at a located point (-cont_restart FILE:K
   -cont_switch). The point is the last one appended (its parent), on strobe slot c->cur. */
PetscErrorCode ContQueueSwitch(Continuation c, ContinuationPointType type, const PetscReal y[], const PetscReal t[],
                               const PetscReal v[])
{
  PetscReal *w, *pd, tw, pn;
  PetscBool  okz = PETSC_TRUE;
  SNES       snes;

  PetscFunctionBeginUser;
  /* BP -> a branch of period p, PD -> of period 2p (its strobe made when it is run).
     The first step off the point predicts along the new branch's direction pd and corrects with pd's part
     W-orthogonal to this branch's tangent t as border (amplitude fixed, lambda free, ContSwitchFirstStep): the branch
     it leaves meets that hyperplane only at distance ~sqrt(step), and neither the side of the bifurcation nor a
     normal-form coefficient is needed.
     BP: the two branches' tangents span the null space of [D F^p - I, dF/dlambda] there: (v, 0) with v the +1
     eigenvector, and (z, 1) with (D F^p - I) z = -dF/dlambda. pd = (v, 0) unless t itself is nearly along it
     (this branch leaves the point along v, as a buckled branch crosses the straight one at a pitchfork); then
     pd = (z, 1) with z W-orthogonal to v (SecondNullVector).
     PD: on the doubled map (F^p applied twice, StrobeSetLegs) the -1 eigenvector v of D F^p has multiplier +1 and
     the period-2p orbits x* +- a v meet the period-p orbit in a pitchfork: the period-2p branch leaves along
     pd = (v, 0) (lambda moves only at second order in a), which need not be W-orthogonal to t (on the N = 32
     test branch, cont_pd_run with -info, |(v, 0) - proj_t| = 0.25 |v|: v is 97 % along t, so a predictor along the
     projection starts on the branch it leaves). */
  PetscCall(PetscMalloc2(c->m + 1, &w, c->m + 1, &pd));
  for (PetscInt k = 0; k < c->m; k++) pd[k] = v[k];
  pd[c->m] = 0;
  pn       = PetscSqrtReal(WDot(c, pd, pd));
  tw       = PetscSqrtReal(PetscMax(pn * pn - PetscSqr(WDot(c, pd, t)), 0)) / pn; /* |(v, 0) - proj_t| / |v| */
  PetscCall(NewtonGetSNES(c->newton, &snes));
  PetscCall(PetscInfo(snes, "%s at mu = %g: |(v, 0) - proj_t| = %g |v|\n", ContinuationPointTypes[type],
                      (double)PetscExpReal(y[c->m]), (double)tw));
  if (type == CONT_POINT_BP && tw < 0.5) {
    PetscCall(PetscInfo(snes,
                        "branch point at mu = %g: this branch leaves along the +1 eigenvector; switching "
                        "along (z, 1)\n",
                        (double)PetscExpReal(y[c->m])));
    PetscCall(SecondNullVector(c, y, v, pd, &okz));
    pn = PetscSqrtReal(WDot(c, pd, pd));
  }
  for (PetscInt k = 0; k <= c->m; k++) w[k] = pd[k];
  tw = WDot(c, w, t);
  for (PetscInt k = 0; k <= c->m; k++) w[k] -= tw * t[k];
  tw = okz ? PetscSqrtReal(WDot(c, w, w)) : 0;
  if (tw > 1e-3 * pn) {
    Start *st;
    for (PetscInt k = 0; k <= c->m; k++) w[k] /= tw;
    PetscCall(ContPushStart(c, type == CONT_POINT_BP ? c->cur : -1, c->npts - 1, y, w, c->switch_ds, 1, type, &st));
    st->slot_parent = c->cur;
    PetscCall(PetscMalloc1(c->m + 1, &st->pred));
    for (PetscInt k = 0; k <= c->m; k++) st->pred[k] = pd[k] / pn;
  } else
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "  cont: no direction off the %s at mu = %g (%s); not switched\n",
                          ContinuationPointTypes[type], (double)PetscExpReal(y[c->m]),
                          okz ? "the new direction lies along the branch's tangent"
                              : "the bordered solve for the second null vector failed"));
  PetscCall(PetscFree2(w, pd));
  PetscFunctionReturn(0);
}

/* The slot of the period-2p branch that leaves a period doubling: its own strobe (and stability) for F^2p, on the same
   integrator and unknowns. */
PetscErrorCode ContAddDoubledBranch(Continuation c, Start *st)
{
  Branch *b;

  PetscFunctionBeginUser;
  PetscCheck(c->nbr < CONT_MAX_BRANCH, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "at most %d branches",
             CONT_MAX_BRANCH);
  b = &c->br[c->nbr];
  PetscCall(StrobeCreate(c->integ, &b->strobe));
  { /* the options of the parent's map (-orbit_* in orbitcont) */
    const char *prefix;
    PetscCall(StrobeGetOptionsPrefix(c->br[st->slot_parent].strobe, &prefix));
    PetscCall(StrobeSetOptionsPrefix(b->strobe, prefix));
  }
  PetscCall(StrobeSetFDType(b->strobe, STROBE_FD_CENTRAL)); /* correctors next to bifurcations (StrobeSetFDType) */
  PetscCall(StrobeSetPeriods(b->strobe, 2 * c->br[st->slot_parent].p));
  PetscCall(StrobeSetFromOptions(b->strobe));
  {
    PetscInt lp;
    PetscCall(StrobeGetLegs(c->br[st->slot_parent].strobe, &lp));
    /* the parent's map applied twice, the map whose pitchfork the doubling is (after the options: -orbit_legs is the
       first branch's) */
    PetscCall(StrobeSetLegs(b->strobe, 2 * lp));
  }
  PetscCall(StrobeSetUp(b->strobe));
  b->p    = 2 * c->br[st->slot_parent].p;
  b->half = st->slot_parent;
  PetscCall(ContBranchSetUp(c, b));
  st->branch = c->nbr++;
  PetscFunctionReturn(0);
}

/* |F^p(x) - x| / max(|x|, 1) on the branch in slot `slot`: how far x is from being a fixed point of that branch's map
   (a period-2p orbit from a period doubling must not be one of the period-p map). */
PetscErrorCode ContFixedPointDefect(Continuation c, PetscInt slot, const PetscReal y[], PetscReal *defect)
{
  PetscInt  cur = c->cur;
  PetscReal d = 0, xn = 0;

  PetscFunctionBeginUser;
  c->cur = slot;
  PetscCall(ContSetLambda(c, y[c->m]));
  PetscCall(StrobeApply(CurStrobe(c), y, c->tmp2));
  for (PetscInt k = 0; k < c->m; k++) d += PetscSqr(c->tmp2[k] - y[k]), xn += y[k] * y[k];
  *defect      = PetscSqrtReal(d) / PetscMax(PetscSqrtReal(xn), 1);
  c->cur       = cur;
  c->lin_valid = PETSC_FALSE;
  PetscFunctionReturn(0);
}

/* The first point of a branch switched onto (branch point or period doubling): the first step along the new
   direction, corrected with it as border (amplitude fixed, lambda free); on failure the step is halved down to
   -cont_ds_min, then the opposite direction is tried (both halves of the new branch leave the point; off a period
   doubling they are the two phases of one period-2p orbit). A period-2p point must not be a period-p orbit
   (ContFixedPointDefect: the period-p orbit solves F^2p too). On success y, t hold the point and its tangent, *ds the
   step that converged, and p0 the point, appended. *ok false: neither direction converged, and the new branch is
   reported lost (the run goes on with its other starts). yn, d, b: work, m + 1 each. */
PetscErrorCode ContSwitchFirstStep(Continuation c, Start *st, PetscReal y[], PetscReal t[], PetscReal yn[],
                                   PetscReal d[], PetscReal b[], PetscReal *ds, ContinuationPoint *p0, PetscBool *ok)
{
  const PetscInt  m   = c->m;
  const PetscReal ds0 = *ds;
  PetscReal       defect;
  PetscInt        its;

  PetscFunctionBeginUser;
  *ok = PETSC_FALSE;
  for (PetscInt sgn = 1; sgn >= -1 && !*ok; sgn -= 2) {
    for (*ds = ds0; *ds >= c->ds_min; *ds *= 0.5) {
      for (PetscInt k = 0; k <= m; k++) b[k] = sgn * st->t[k], d[k] = sgn * st->pred[k];
      /* off a branch point the predicted direction is only approximate: a looser jump bound (1) than
         -cont_max_correction */
      PetscCall(ContCorrect(c, y, d, *ds, b, 1, yn, &its, ok));
      if (*ok) {
        PetscCall(ContTangent(c, yn, b, t, ok));
        if (!*ok) PetscCall(PetscStrcpy(c->refusal, "the tangent solve failed"));
      }
      if (*ok && st->from == CONT_POINT_PD) {
        PetscReal dx = 0, xn = 0;
        for (PetscInt k = 0; k < m; k++) dx += PetscSqr(yn[k] - y[k]), xn += yn[k] * yn[k];
        dx = PetscSqrtReal(dx) / PetscMax(PetscSqrtReal(xn), 1);
        PetscCall(ContFixedPointDefect(c, st->slot_parent, yn, &defect));
        /* F^p flips the offset along v: |F^p(x) - x| ~ 2 |x - x*| on the new branch, ~ 0 on the branch it leaves */
        *ok = (PetscBool)(defect > 0.5 * dx);
        if (!*ok)
          PetscCall(PetscSNPrintf(c->refusal, sizeof(c->refusal), "landed on the period-%" PetscInt_FMT " orbit",
                                  c->br[st->slot_parent].p));
        PetscCall(PetscPrintf(PETSC_COMM_SELF,
                              "  cont: period-%" PetscInt_FMT " point at mu = %.6e, |F^%" PetscInt_FMT
                              "(x) - x| = %.3e |x|: %s\n",
                              c->br[c->cur].p, (double)PetscExpReal(yn[m]), c->br[st->slot_parent].p, (double)defect,
                              *ok ? "not a period-p orbit" : "the period-p orbit again, refused"));
      }
      if (*ok) break; /* *ds: the step that converged */
      if (c->monitor)
        PetscCall(PetscPrintf(PETSC_COMM_SELF,
                              "  cont: first step %.3e off the %s at mu = %.6e (direction %+d) refused (corrector "
                              "%" PetscInt_FMT " its, %s); %s\n",
                              (double)*ds, ContinuationPointTypes[st->from], (double)PetscExpReal(y[m]), (int)sgn, its,
                              c->refusal, 0.5 * *ds >= c->ds_min ? "halved" : "next direction"));
    }
  }
  if (!*ok) {
    c->nlost++;
    c->nlabels--; /* no point carries this branch's label */
    PetscCall(PetscPrintf(PETSC_COMM_SELF,
                          "continuation: the branch from the %s at mu = %g is LOST: the corrector failed on its first "
                          "step in both directions down to -cont_ds_min %g; try another -cont_switch_ds or "
                          "-cont_ds_min\n",
                          ContinuationPointTypes[st->from], (double)PetscExpReal(y[m]), (double)c->ds_min));
    PetscFunctionReturn(0);
  }
  PetscCall(PetscArraycpy(y, yn, m + 1));
  PetscCall(ContEvaluate(c, y, p0));
  p0->newton = its;
  p0->type   = CONT_POINT_START;
  p0->ds     = *ds;
  PetscCall(ContAppendPoint(c, p0, y, t, NULL));
  PetscFunctionReturn(0);
}

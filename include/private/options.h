/* Option queries that refuse an option given without its value. PETSc 3.18 treats "-mu" followed by another option
   (or by nothing) as not set, so "orbitfind -mu -p 2" ran at the default mu without a word. These wrap the
   PetscOptionsXxx() queries of a PetscOptionsBegin() block (they use its PetscOptionsObject) and stop with an error
   that names the option. Flags (PetscOptionsBool) take no value and are not wrapped. The options PETSc objects read
   themselves (-snes_*, -ksp_*, -integ_ts_*, -stab_eps_*) keep PETSc's behaviour. */
#pragma once
#include <petscsys.h>

static inline PetscErrorCode OFRequireValue_Private(PetscErrorCode ierr, PetscOptionItems *obj, const char opt[])
{
  char      buf[2];
  PetscBool set;

  if (ierr) return ierr;
  PetscFunctionBegin;
  PetscCall(PetscOptionsGetString(obj->options, obj->prefix, opt, buf, sizeof(buf), &set));
  PetscCheck(!set || buf[0], PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG, "-%s%s: needs a value (it is followed by another option or by nothing)", obj->prefix ? obj->prefix : "", opt + 1);
  PetscFunctionReturn(0);
}

#define OFOptionsReal(a, b, c, d, e, f)            OFRequireValue_Private(PetscOptionsReal(a, b, c, d, e, f), PetscOptionsObject, a)
#define OFOptionsInt(a, b, c, d, e, f)             OFRequireValue_Private(PetscOptionsInt(a, b, c, d, e, f), PetscOptionsObject, a)
#define OFOptionsEnum(a, b, c, d, e, f, g)         OFRequireValue_Private(PetscOptionsEnum(a, b, c, d, e, f, g), PetscOptionsObject, a)
#define OFOptionsString(a, b, c, d, e, f, g)       OFRequireValue_Private(PetscOptionsString(a, b, c, d, e, f, g), PetscOptionsObject, a)
#define OFOptionsRealArray(a, b, c, d, e, f)       OFRequireValue_Private(PetscOptionsRealArray(a, b, c, d, e, f), PetscOptionsObject, a)
#define OFOptionsStringArray(a, b, c, d, e, f)     OFRequireValue_Private(PetscOptionsStringArray(a, b, c, d, e, f), PetscOptionsObject, a)

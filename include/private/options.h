/* Option queries that refuse an option given without its value. PETSc 3.18 treats "-mu" followed by another option
   (or by nothing) as not set, so "orbitfind -mu -p 2" ran at the default mu without a word. These wrap the
   PetscOptionsXxx() queries of a PetscOptionsBegin() block (they use its PetscOptionsObject) and stop with an error
   that names the option. Flags (PetscOptionsBool) take no value and are not wrapped. The options PETSc objects read
   themselves (-snes_*, -ksp_*, -integ_ts_*, -stab_eps_*) keep PETSc's behaviour. */
#pragma once
#include <petscsys.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>

/* An error inside a PetscOptionsBegin() block returns past its PetscOptionsEnd(), which frees the block's title and
   prefix (PetscOptionsBegin allocates them): every wrapper below ends the block itself before it returns an error,
   so that a program stopped by a bad option value leaves nothing allocated (-malloc_dump). A block whose query
   failed is not used again: the error ends the program. */
static inline PetscErrorCode OFEndOnError_Private(PetscErrorCode ierr, PetscOptionItems *obj)
{
  if (ierr) (void)PetscOptionsEnd_Private(obj);
  return ierr;
}

static inline PetscErrorCode OFRequireValue_Private(PetscErrorCode ierr, PetscOptionItems *obj, const char opt[])
{
  char      buf[2];
  PetscBool set;

  if (ierr) return ierr;
  PetscFunctionBegin;
  PetscCall(PetscOptionsGetString(obj->options, obj->prefix, opt, buf, sizeof(buf), &set));
  PetscCheck(!set || buf[0], PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
             "-%s%s: needs a value (it is followed by another option or by nothing)", obj->prefix ? obj->prefix : "",
             opt + 1);
  PetscFunctionReturn(0);
}

/* An integer option is first read as text and parsed in 64 bits (strtoll, or strtod for forms such as 1e11), so a
   value beyond the PetscInt range stops with a message that names the option, the value and the limit (PETSc
   3.18's own parse wraps 3000000000 to -1294967296 without a word). Text that is no number is left to PETSc's
   parse and its message. */
static inline PetscErrorCode OFOptionsIntRange_Private(PetscOptionItems *obj, const char opt[], const char text[],
                                                       const char man[], PetscInt cur, PetscInt *val, PetscBool *set)
{
  char      buf[256], *end;
  PetscBool has;

  PetscFunctionBegin;
  PetscCall(PetscOptionsGetString(obj->options, obj->prefix, opt, buf, sizeof(buf), &has));
  if (has && buf[0]) {
    const char *name = opt + 1;
    long long   v;
    errno = 0;
    v     = strtoll(buf, &end, 10);
    if (*end || errno == ERANGE) { /* 1e11, or beyond long long: in range, PETSc's parse refuses a real */
      double d = strtod(buf, &end);
      if (!*end && end != buf) {
        PetscCheck(d >= (double)PETSC_MIN_INT && d <= (double)PETSC_MAX_INT, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
                   "-%s%s %s: out of range: an integer option is at most %d (and at least %d)",
                   obj->prefix ? obj->prefix : "", name, buf, (int)PETSC_MAX_INT, (int)PETSC_MIN_INT);
      }
    } else
      PetscCheck(v >= PETSC_MIN_INT && v <= PETSC_MAX_INT, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
                 "-%s%s %s: out of range: an integer option is at most %d (and at least %d)",
                 obj->prefix ? obj->prefix : "", name, buf, (int)PETSC_MAX_INT, (int)PETSC_MIN_INT);
  }
  PetscCall(PetscOptionsInt_Private(obj, opt, text, man, cur, val, set, PETSC_MIN_INT, PETSC_MAX_INT));
  PetscFunctionReturn(0);
}

/* The value of a choice option is checked against its list first, with PETSc's message: PETSc 3.18's own check
   (PetscOptionsGetEList) returns its error without freeing the two strings it allocated. */
static inline PetscErrorCode OFOptionsEnum_Private(PetscOptionItems *obj, const char opt[], const char text[],
                                                   const char man[], const char *const *list, PetscEnum cur,
                                                   PetscEnum *val, PetscBool *set)
{
  char      buf[256], avail[1024] = "";
  PetscBool has, found;
  PetscEnum e;

  PetscFunctionBegin;
  PetscCall(PetscOptionsGetString(obj->options, obj->prefix, opt, buf, sizeof(buf), &has));
  if (has && buf[0]) {
    PetscCall(PetscEnumFind(list, buf, &e, &found));
    if (!found) {
      PetscInt n = 0;
      while (list[n]) n++;
      for (PetscInt i = 0; i + 2 < n; i++) { /* the names, without the enum's type name and prefix */
        PetscCall(PetscStrlcat(avail, list[i], sizeof(avail)));
        PetscCall(PetscStrlcat(avail, " ", sizeof(avail)));
      }
      PetscCall(PetscStrtolower(avail));
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_USER, "Unknown option %s for -%s%s. Available options: %s", buf,
              obj->prefix ? obj->prefix : "", opt + 1, avail);
    }
  }
  PetscCall(PetscOptionsEnum_Private(obj, opt, text, man, list, cur, val, set));
  PetscFunctionReturn(0);
}

/* A call of a helper that reads options of the enclosing block (it takes PetscOptionsObject) and checks them there:
   the block is ended when it fails, as by the wrappers below. */
#define OFOptionsCall(call) OFEndOnError_Private(call, PetscOptionsObject)
/* a query q of option a: its value required, the block ended when it fails */
#define OFQuery_Private(q, a) \
  OFEndOnError_Private(OFRequireValue_Private(q, PetscOptionsObject, a), PetscOptionsObject)
#define OFOptionsReal(a, b, c, d, e, f)        OFQuery_Private(PetscOptionsReal(a, b, c, d, e, f), a)
#define OFOptionsInt(a, b, c, d, e, f) \
  OFQuery_Private(OFOptionsIntRange_Private(PetscOptionsObject, a, b, c, d, e, f), a)
#define OFOptionsEnum(a, b, c, d, e, f, g) \
  OFQuery_Private(OFOptionsEnum_Private(PetscOptionsObject, a, b, c, d, e, f, g), a)
#define OFOptionsString(a, b, c, d, e, f, g)   OFQuery_Private(PetscOptionsString(a, b, c, d, e, f, g), a)
#define OFOptionsRealArray(a, b, c, d, e, f)   OFQuery_Private(PetscOptionsRealArray(a, b, c, d, e, f), a)
#define OFOptionsStringArray(a, b, c, d, e, f) OFQuery_Private(PetscOptionsStringArray(a, b, c, d, e, f), a)

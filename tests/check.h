/* Shared by the unit tests: CHECK(cond, fmt, ...) counts a failure and prints it without stopping the test, so
   one run reports every failed property; main() returns non-zero when failures > 0. */
#pragma once
#include <petscsys.h>

static PetscInt failures = 0;

#define CHECK(cond, ...) \
  do { \
    if (!(cond)) { \
      failures++; \
      PetscCall(PetscPrintf(PETSC_COMM_SELF, "FAIL: " __VA_ARGS__)); \
    } \
  } while (0)

/* Every option a test case set must have been used: a misspelt option would silently test something else. */
static inline PetscErrorCode CheckOptionsUsed(PetscOptions opt)
{
  PetscInt nleft, cnt;
  char   **names, **values;

  PetscFunctionBeginUser;
  PetscCall(PetscOptionsAllUsed(opt, &nleft));
  if (!nleft) PetscFunctionReturn(0);
  PetscCall(PetscOptionsLeftGet(opt, &cnt, &names, &values));
  for (PetscInt i = 0; i < cnt; i++)
    CHECK(PETSC_FALSE, "option -%s %s was never used\n", names[i], values[i] ? values[i] : "");
  PetscCall(PetscOptionsLeftRestore(opt, &cnt, &names, &values));
  PetscFunctionReturn(0);
}

/* A test case's own options database, pushed (PetscOptionsPush): the options of common, then of opts (either may be
   NULL). CheckOptionsPop() pops and destroys it. */
static inline PetscErrorCode CheckOptionsPush(const char *common, const char *opts, PetscOptions *opt)
{
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsCreate(opt));
  PetscCall(PetscOptionsPush(*opt));
  if (common) PetscCall(PetscOptionsInsertString(*opt, common));
  if (opts) PetscCall(PetscOptionsInsertString(*opt, opts));
  PetscFunctionReturn(0);
}

static inline PetscErrorCode CheckOptionsPop(PetscOptions *opt)
{
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsPop());
  PetscCall(PetscOptionsDestroy(opt));
  PetscFunctionReturn(0);
}

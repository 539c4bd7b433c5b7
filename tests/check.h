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

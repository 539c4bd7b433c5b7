/* Filament CUDA backend: the batched right-hand side V = M(R) F(R) + G R through cuda/ofcuda.
   Host side only; the kernels know nothing of PETSc. In a build without CUDA every entry but
   FilamentCUDAAvailable and FilamentCUDADestroy fails loudly rather than falling back to the CPU. */
#include <private/filamentimpl.h>

#if defined(ORBITFIND_HAVE_CUDA)
  #include <limits.h>
  #include <ofcuda.h>

  #if !defined(PETSC_USE_REAL_DOUBLE)
    #error "the CUDA backend computes in double precision: PetscReal must be double"
  #endif

  /* ofcuda returns cudaError_t codes; turn them into PETSc errors that carry the CUDA text */
  #define OFCUDACall(...) \
    do { \
      int ofcuda_ierr_ = (__VA_ARGS__); \
      PetscCheck(!ofcuda_ierr_, PETSC_COMM_SELF, PETSC_ERR_LIB, "CUDA error %d (%s) in %s", ofcuda_ierr_, ofcuda_error_string(ofcuda_ierr_), #__VA_ARGS__); \
    } while (0)

PetscErrorCode FilamentCUDAAvailable(PetscBool *avail)
{
  PetscFunctionBeginUser;
  *avail = ofcuda_device_count() > 0 ? PETSC_TRUE : PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentCUDASetUp(Filament f)
{
  ofcuda_ctx *ctx;

  PetscFunctionBeginUser;
  PetscCheck(ofcuda_device_count() > 0, f->comm, PETSC_ERR_SUP, "-mobility_type cuda: no CUDA device is visible to this process (driver missing, or CUDA_VISIBLE_DEVICES empty); use -mobility_type cpu");
  PetscCall(FilamentCUDADestroy(f)); /* N or dim may have changed since the last SetUp */
  { /* one rank per GPU: rank r of PETSC_COMM_WORLD binds device r mod count (several ranks may share one) */
    PetscMPIInt rank;
    int         count = ofcuda_device_count();
    PetscCallMPI(MPI_Comm_rank(PETSC_COMM_WORLD, &rank));
    OFCUDACall(ofcuda_set_device(rank % count));
    PetscCall(PetscInfo(NULL, "rank %d uses CUDA device %d of %d\n", rank, rank % count, count));
  }
  OFCUDACall(ofcuda_create((int)f->N, (int)f->dim, 1, &ctx));
  f->cuda = ctx;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentCUDAVelocityBatch(Filament f, PetscInt nb, PetscReal t, const PetscReal R[], PetscReal V[])
{
  PetscReal G[9];

  PetscFunctionBeginUser;
  PetscCheck(f->cuda, f->comm, PETSC_ERR_ORDER, "FilamentCUDASetUp() has not been called");
  PetscCheck(nb >= 1 && nb <= INT_MAX, f->comm, PETSC_ERR_ARG_OUTOFRANGE, "Batch size %" PetscInt_FMT " out of range for the CUDA backend", nb);
  PetscCall(FilamentFlowGradient(f, t, G));
  OFCUDACall(ofcuda_velocity((ofcuda_ctx *)f->cuda, (int)nb, R, G, f->a, f->d, f->B, f->H, f->mu0, f->hydro == FILAMENT_HYDRO_LOCAL ? 1 : 0, V));
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentCUDADestroy(Filament f)
{
  PetscFunctionBeginUser;
  if (f->cuda) OFCUDACall(ofcuda_destroy((ofcuda_ctx *)f->cuda));
  f->cuda = NULL;
  PetscFunctionReturn(0);
}

#else /* !ORBITFIND_HAVE_CUDA */

  #define FILAMENT_NO_CUDA_MSG "orbitfind was built without CUDA (nvcc not found at configure time): -mobility_type cuda is unavailable; use -mobility_type cpu"

PetscErrorCode FilamentCUDAAvailable(PetscBool *avail)
{
  PetscFunctionBeginUser;
  *avail = PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode FilamentCUDASetUp(Filament f)
{
  PetscFunctionBeginUser;
  SETERRQ(f->comm, PETSC_ERR_SUP, FILAMENT_NO_CUDA_MSG);
}

PetscErrorCode FilamentCUDAVelocityBatch(Filament f, PetscInt nb, PetscReal t, const PetscReal R[], PetscReal V[])
{
  PetscFunctionBeginUser;
  (void)nb;
  (void)t;
  (void)R;
  (void)V;
  SETERRQ(f->comm, PETSC_ERR_SUP, FILAMENT_NO_CUDA_MSG);
}

PetscErrorCode FilamentCUDADestroy(Filament f)
{
  PetscFunctionBeginUser;
  f->cuda = NULL;
  PetscFunctionReturn(0);
}

#endif

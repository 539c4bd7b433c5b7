# orbitfind: periodic orbits of an elastic filament in periodically driven Stokes flow.
cmake_minimum_required(VERSION 3.18)
project(orbitfind LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# no FMA contraction: the CUDA kernel reproduces the CPU forces operation by operation (tests/test_cuda.c, 1e-12).
# -fno-math-errno -fno-trapping-math change no result (IEEE arithmetic, no reassociation); they let GCC inline sqrt
# and vectorize loops with selects, such as the planar Jacobian's pair loop (src/filament.c, JacobianColumns2).
set(CMAKE_C_FLAGS_RELEASE "-O3 -march=x86-64-v3 -ffp-contract=off -fno-math-errno -fno-trapping-math")

# -DORBITFIND_SANITIZE=ON: AddressSanitizer and UndefinedBehaviorSanitizer, halting at the first error
# (tests/sanitize.sh builds the suite with it in build-sanitize and runs it)
option(ORBITFIND_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(ORBITFIND_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(PETSC REQUIRED IMPORTED_TARGET PETSc)
pkg_check_modules(SLEPC REQUIRED IMPORTED_TARGET SLEPc)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5-openmpi)
find_package(MPI REQUIRED COMPONENTS C)

# CUDA is optional: without nvcc the build succeeds and -mobility_type cuda fails at run time.
option(ORBITFIND_ENABLE_CUDA "Build the CUDA right-hand-side backend when nvcc is found" ON)
set(ORBITFIND_HAVE_CUDA OFF)
if(ORBITFIND_ENABLE_CUDA)
  include(CheckLanguage)
  if(NOT CMAKE_CUDA_COMPILER AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif()
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 90)
    endif()
    enable_language(CUDA)
    find_package(CUDAToolkit REQUIRED)
    set(ORBITFIND_HAVE_CUDA ON)
  endif()
endif()
message(STATUS "orbitfind: CUDA backend ${ORBITFIND_HAVE_CUDA}")

# the library is every src/*.c except the programs' mains (src/<program>_main.c)
file(GLOB OF_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.c)
list(FILTER OF_LIB_SOURCES EXCLUDE REGEX "_main\\.c$")
add_library(orbitfind ${OF_LIB_SOURCES})
target_include_directories(orbitfind PUBLIC ${CMAKE_SOURCE_DIR}/include)
target_link_libraries(orbitfind PUBLIC PkgConfig::SLEPC PkgConfig::PETSC PkgConfig::HDF5 MPI::MPI_C lapack blas m)
if(ORBITFIND_HAVE_CUDA)
  add_library(orbitfind_cuda STATIC cuda/ofcuda.cu cuda/ofcuda_step.cu)
  target_include_directories(orbitfind_cuda PUBLIC ${CMAKE_SOURCE_DIR}/cuda)
  target_include_directories(orbitfind_cuda PRIVATE ${CUDAToolkit_INCLUDE_DIRS}) # cusolverDn.h: types only, the library is dlopen()ed
  target_link_libraries(orbitfind_cuda PUBLIC ${CMAKE_DL_LIBS} lapack blas) # BLAS and LAPACK: the step object on the host
  set_target_properties(orbitfind_cuda PROPERTIES POSITION_INDEPENDENT_CODE ON CUDA_RUNTIME_LIBRARY Static)
  target_compile_definitions(orbitfind PUBLIC ORBITFIND_HAVE_CUDA=1)
  target_link_libraries(orbitfind PUBLIC orbitfind_cuda CUDA::cudart_static)
  add_executable(gpu_kernel_bench bench/gpu_kernel_bench.cu)
  target_link_libraries(gpu_kernel_bench PRIVATE orbitfind_cuda)
endif()

# one executable per src/<program>_main.c
file(GLOB OF_PROGRAMS CONFIGURE_DEPENDS RELATIVE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/src/*_main.c)
list(TRANSFORM OF_PROGRAMS REPLACE "_main\\.c$" "")
foreach(prog ${OF_PROGRAMS})
  add_executable(${prog}_exe src/${prog}_main.c)
  set_target_properties(${prog}_exe PROPERTIES OUTPUT_NAME ${prog})
  target_link_libraries(${prog}_exe PRIVATE orbitfind)
endforeach()

# CPU cost of the right-hand side and the implicit step's Jacobian (bench/RESULTS.md); built on demand
add_executable(bench_rhs_jacobian EXCLUDE_FROM_ALL bench/rhs_jacobian.c)
target_link_libraries(bench_rhs_jacobian PRIVATE orbitfind)

# the derivative's cost against the map's (bench/tangent_cost.sh); built on demand
add_executable(bench_tangent_cost EXCLUDE_FROM_ALL bench/tangent_cost.c)
target_link_libraries(bench_tangent_cost PRIVATE orbitfind)

enable_testing()
add_subdirectory(tests)

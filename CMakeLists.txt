cmake_minimum_required(VERSION 3.22)
project(sphfsi VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# The pair loops are written for the compiler to vectorise (gathers need AVX2 or AVX-512); a
# build for other machines turns this off and runs the same code with SSE2.
option(SPHFSI_NATIVE "Compile for the host CPU (-march=native)" ON)
option(SPHFSI_BUILD_TESTS "Build the test suite" ON)
option(BUILD_SHARED_LIBS "Build sph, rigid and fsi as shared libraries" OFF)
include(GNUInstallDirs)

# Eigen's ABI. Eigen aligns its fixed-size vectorisable types (Quaterniond, Isometry3d, Vector4d,
# Vector2d, ...) to the widest vector the compiler may use: 16 bytes with plain x86-64 flags, 32
# with -march=native on AVX, 64 on AVX-512. Public structs hold such types (rigid::BodyDesc and
# BodyState, sph::RigidState, fsi::BodySpec, ...), so a program built with other flags than the
# libraries saw other sizes and member offsets, and crashed in RigidWorld::add_body. The cap
# below is part of the targets' interface (PUBLIC, and in sphfsi.pc): the libraries and every
# consumer agree whatever their -march. 16 is what plain x86-64 and AArch64 flags give anyway,
# so a consumer that misses the definitions still agrees unless it raises the ISA, and then
# sph/common.hpp and rigid/rigid_world.hpp stop its build. The engine loses nothing: its hot
# loops use arrays and 3-vectors, which Eigen never aligns (docs/PERFORMANCE.md, "Eigen
# alignment cap"). Rejected: Eigen types out of the public structs (an API change), or installed
# libraries for a baseline ISA (the pair loops need AVX2 gathers to vectorise).
# The heap cap (EIGEN_MAX_ALIGN_BYTES) is fixed too, for the ODR: inline functions, Eigen's
# (aligned_malloc and aligned_free, the kernels) and our headers', are compiled into both the
# libraries and the consumer, with different -march, and the linker keeps one copy of each
# non-inlined one for the whole program. With the same caps the copies agree on every layout and
# allocation (memory that one copy allocates the other can free) and differ only in their
# instructions: the AVX copy runs wherever the -march=native library itself can, and the plain
# one anywhere; results can differ in the last bit where -march=native contracts a*b+c into an
# FMA. A static link keeps the copy it sees first (usually the consumer's); shared libraries
# are linked with -Bsymbolic-functions (cmake/sphfsiInstall.cmake) so that they always call
# their own and the engine's results do not depend on the consumer's flags.
set(SPHFSI_EIGEN_ABI_DEFINITIONS EIGEN_MAX_ALIGN_BYTES=16 EIGEN_MAX_STATIC_ALIGN_BYTES=16)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)

# Bullet: Debian ships a double-precision build beside the float one (the target bullet_f64;
# the installed package's config file makes the same one, sphfsi::bullet_f64, for consumers).
find_package(Bullet REQUIRED CONFIG CONFIGS BulletConfig-float64.cmake)
include(cmake/sphfsiBulletF64.cmake)
# No alias sphfsi::bullet_f64 here: rigid's installed interface names that target, and an alias
# of the same name would make the export look for bullet_f64 in the export set.
sphfsi_add_bullet_f64(bullet_f64)

find_package(fcl REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(tinyobjloader REQUIRED CONFIG)
# Checkpoints (fsi/src/checkpoint.cpp): HDF5's C library (Debian libhdf5-dev).
# FindHDF5 compiles a C test program.
enable_language(C)
find_package(HDF5 REQUIRED COMPONENTS C)
# MPI (Debian libopenmpi-dev): mpirun -np N fsi-run runs one scene over N processes
# (docs/SCALE_OUT.md). On by default where it is found; the build without it is the same engine
# on one process.
find_package(MPI QUIET COMPONENTS C)
option(SPHFSI_MPI "Build the MPI domain decomposition (needs MPI)" ${MPI_C_FOUND})
if(SPHFSI_MPI AND NOT MPI_C_FOUND)
  message(FATAL_ERROR "SPHFSI_MPI needs MPI (Debian: libopenmpi-dev openmpi-bin; scripts/install-deps.sh)")
endif()

# Warnings for our own code only.
add_library(sphfsi_warnings INTERFACE)
target_compile_options(sphfsi_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(SPHFSI_NATIVE)
  add_compile_options(-march=native)
endif()

# Sanitizers (the sanitizer stage of .ci/run, scripts/sanitize.sh): -DSPHFSI_SANITIZE=address,undefined
# builds every target with them; any report stops the program (no recovery), so a test fails.
set(SPHFSI_SANITIZE "" CACHE STRING "sanitizers to build with, as for -fsanitize= (e.g. address,undefined)")
if(SPHFSI_SANITIZE)
  add_compile_options(-fsanitize=${SPHFSI_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${SPHFSI_SANITIZE})
endif()

# libFuzzer targets (tests/fuzz/): -DSPHFSI_FUZZ=ON, with clang. The readers the targets feed
# (rigid: meshes; fsi: scenes, overrides, building a world) are compiled with libFuzzer's
# coverage instrumentation (fuzzer-no-link, SPHFSI_FUZZ_FLAGS); sph's solver loops and the tests
# are not, so that the sanitizer stage's tests run at the sanitizers' own speed (its comparison
# hooks made the pair loops some twice as slow again).
option(SPHFSI_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang)" OFF)
if(SPHFSI_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SPHFSI_FUZZ needs clang (libFuzzer), got ${CMAKE_CXX_COMPILER_ID}: "
                        "configure with -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  set(SPHFSI_FUZZ_FLAGS -fsanitize=fuzzer-no-link)
endif()

# The Python module sphfsi (python/, docs/PYTHON.md), on by default where pybind11 is found.
# Debian's python3-numpy and python3-pytest are installed for /usr/bin/python3, and a pyenv or
# virtualenv python3 earlier on PATH lacks them, so the system interpreter is the default
# (-DPython_EXECUTABLE=... chooses another). FindPython (PYBIND11_FINDPYTHON) honours that
# variable; pybind11's older FindPythonInterp mode would not.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the sphfsi module and its tests")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
option(SPHFSI_PYTHON "Build the Python module sphfsi (needs pybind11)" ${pybind11_FOUND})
if(SPHFSI_PYTHON)
  if(NOT pybind11_FOUND)
    message(FATAL_ERROR "SPHFSI_PYTHON needs pybind11 (Debian: pybind11-dev python3-dev; scripts/install-deps.sh)")
  endif()
  # The extension is a shared object that links the static sph, rigid and fsi into itself.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

if(BUILD_SHARED_LIBS AND NOT DEFINED CMAKE_INSTALL_RPATH)
  # The installed fsi-run finds the installed libraries wherever the prefix is moved.
  file(RELATIVE_PATH _sphfsi_bin_to_lib "/p/${CMAKE_INSTALL_BINDIR}" "/p/${CMAKE_INSTALL_LIBDIR}")
  set(CMAKE_INSTALL_RPATH "$ORIGIN/${_sphfsi_bin_to_lib}")
endif()

add_subdirectory(sph)
add_subdirectory(rigid)
add_subdirectory(fsi)
add_subdirectory(demos)

include(cmake/sphfsiInstall.cmake)

if(SPHFSI_BUILD_TESTS)
  find_package(Catch2 2.13 REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()

# After enable_testing(), which its tests need.
if(SPHFSI_PYTHON)
  add_subdirectory(python)
endif()

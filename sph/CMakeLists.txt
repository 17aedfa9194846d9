# The SPH fluid module. Knows nothing of Bullet.
add_library(sph
  src/kernels.cpp
  src/particles.cpp
  src/neighbor_grid.cpp
  src/walls.cpp
  src/fluid_system.cpp
  src/bce.cpp
)
target_include_directories(sph PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# sqrt without errno, so that the pair loops vectorise; nothing here reads errno.
target_compile_options(sph PRIVATE -fno-math-errno)
# OpenMP only inside the library: the headers use none.
target_link_libraries(sph PUBLIC Eigen3::Eigen PRIVATE OpenMP::OpenMP_CXX $<BUILD_INTERFACE:sphfsi_warnings>)
target_compile_definitions(sph PUBLIC ${SPHFSI_EIGEN_ABI_DEFINITIONS})  # why: CMakeLists.txt
# The default density diffusion ("none", "molteni", "fourtakas"); the suite is validated with
# the term on and off (docs/VALIDATION.md): cmake -DSPHFSI_DEFAULT_DENSITY_DIFFUSION=none.
set(SPHFSI_DEFAULT_DENSITY_DIFFUSION "" CACHE STRING "default of solver.density_diffusion (empty: none)")
if(SPHFSI_DEFAULT_DENSITY_DIFFUSION)
  target_compile_definitions(sph PRIVATE SPHFSI_DEFAULT_DENSITY_DIFFUSION="${SPHFSI_DEFAULT_DENSITY_DIFFUSION}")
endif()
# The sanitizer stage (scripts/sanitize.sh) compiles at -O1 for its build's time, all but the
# solver, whose loops set its tests' time.
if(SPHFSI_SANITIZE)
  target_compile_options(sph PRIVATE -O2)
endif()

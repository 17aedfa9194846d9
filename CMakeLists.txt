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

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)

# Bullet: Debian ships a double-precision build beside the float one. Its config also lists
# BulletInverseDynamics-float64, which is not shipped, so the libraries are named explicitly.
find_package(Bullet REQUIRED CONFIG CONFIGS BulletConfig-float64.cmake)
add_library(bullet_f64 INTERFACE)
target_include_directories(bullet_f64 SYSTEM INTERFACE "${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR}")
target_compile_definitions(bullet_f64 INTERFACE BT_USE_DOUBLE_PRECISION)
target_link_libraries(bullet_f64 INTERFACE BulletDynamics-float64 BulletCollision-float64 LinearMath-float64)

find_package(fcl REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(tinyobjloader REQUIRED CONFIG)

# Warnings for our own code only.
add_library(sphfsi_warnings INTERFACE)
target_compile_options(sphfsi_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(SPHFSI_NATIVE)
  add_compile_options(-march=native)
endif()

add_subdirectory(sph)
add_subdirectory(rigid)
add_subdirectory(fsi)
add_subdirectory(demos)

if(SPHFSI_BUILD_TESTS)
  find_package(Catch2 2.13 REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()

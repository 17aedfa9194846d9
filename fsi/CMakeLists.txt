# The coupling: the only module that sees both sph/ and rigid/. Also scene files, their output
# and the fsi-run command.

# The default scene of fsi-run is the file demos/scenes/dam_break_box.json, embedded.
set(SPHFSI_DEFAULT_SCENE ${PROJECT_SOURCE_DIR}/demos/scenes/dam_break_box.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${SPHFSI_DEFAULT_SCENE})
file(READ ${SPHFSI_DEFAULT_SCENE} SPHFSI_DEFAULT_SCENE_TEXT)
configure_file(src/default_scene.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/default_scene.cpp @ONLY)

add_library(fsi
  src/bce_sampling.cpp
  src/mesh_query.cpp
  src/mesh_bvh_load.cpp
  src/coupling.cpp
  src/scene_schema.cpp
  src/scene_read.cpp
  src/scene_write.cpp
  src/scene_override.cpp
  src/world.cpp
  src/build_world.cpp
  src/resources.cpp
  src/probes.cpp
  src/vtk.cpp
  src/output_files.cpp
  src/run_loop.cpp
  src/checkpoint.cpp
  src/mpi_partition.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/default_scene.cpp
)
target_include_directories(fsi PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(fsi PUBLIC sph rigid nlohmann_json::nlohmann_json PRIVATE HDF5::HDF5 ${CMAKE_DL_LIBS}
                      $<BUILD_INTERFACE:sphfsi_warnings>)

# FCL's bounding-volume tree, in a module that fsi loads the first time a mesh is queried
# (src/mesh_bvh.hpp): a process that samples no mesh does not load FCL, 3 MB resident.
set(SPHFSI_MESH_BVH_NAME ${CMAKE_SHARED_MODULE_PREFIX}sphfsi_mesh_bvh-${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}${CMAKE_SHARED_MODULE_SUFFIX})
add_library(sphfsi_mesh_bvh MODULE src/mesh_bvh.cpp)
set_target_properties(sphfsi_mesh_bvh PROPERTIES PREFIX "" SUFFIX "" OUTPUT_NAME ${SPHFSI_MESH_BVH_NAME}
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
# The mesh's layout (rigid/mesh.hpp, Eigen's ABI defines) from rigid; none of its code is linked.
target_include_directories(sphfsi_mesh_bvh PRIVATE ${PROJECT_SOURCE_DIR}/rigid/include)
target_compile_definitions(sphfsi_mesh_bvh PRIVATE ${SPHFSI_EIGEN_ABI_DEFINITIONS})
target_link_libraries(sphfsi_mesh_bvh PRIVATE fcl Eigen3::Eigen sphfsi_warnings)
set_source_files_properties(src/mesh_bvh.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
install(TARGETS sphfsi_mesh_bvh LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
add_dependencies(fsi sphfsi_mesh_bvh)
# Where the loader looks (src/mesh_bvh.hpp): this build tree, and an installed program's
# library directory, relative to the program.
file(RELATIVE_PATH _sphfsi_bin_to_lib "/p/${CMAKE_INSTALL_BINDIR}" "/p/${CMAKE_INSTALL_LIBDIR}")
set_source_files_properties(src/mesh_bvh_load.cpp PROPERTIES COMPILE_DEFINITIONS
  "SPHFSI_MESH_BVH_NAME=\"${SPHFSI_MESH_BVH_NAME}\";SPHFSI_MESH_BVH_BUILD_PATH=\"$<TARGET_FILE:sphfsi_mesh_bvh>\";SPHFSI_BIN_TO_LIB=\"${_sphfsi_bin_to_lib}\"")
if(SPHFSI_MPI)
  target_link_libraries(fsi PRIVATE MPI::MPI_C)
  target_compile_definitions(fsi PRIVATE SPHFSI_HAVE_MPI=1)
endif()
set_source_files_properties(src/output_files.cpp PROPERTIES COMPILE_DEFINITIONS SPHFSI_VERSION="${PROJECT_VERSION}")
# Exact orientation predicates: every product and sum rounded on its own (no contraction to FMA).
set_source_files_properties(src/mesh_query.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
# Its own translation unit in a unity build (scripts/sanitize.sh): it defines OMPI_SKIP_MPICXX
# before including mpi.h, which a file batched before it (hdf5.h of a parallel HDF5) could include.
set_source_files_properties(src/mpi_partition.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

add_executable(fsi-run app/fsi_run.cpp)
target_link_libraries(fsi-run PRIVATE fsi sphfsi_warnings)
install(TARGETS fsi-run)

target_compile_options(fsi PRIVATE ${SPHFSI_FUZZ_FLAGS})  # -DSPHFSI_FUZZ=ON: libFuzzer coverage

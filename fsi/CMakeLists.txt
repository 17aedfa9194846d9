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
target_link_libraries(fsi PUBLIC sph rigid nlohmann_json::nlohmann_json PRIVATE fcl HDF5::HDF5 $<BUILD_INTERFACE:sphfsi_warnings>)
if(SPHFSI_MPI)
  target_link_libraries(fsi PRIVATE MPI::MPI_C)
  target_compile_definitions(fsi PRIVATE SPHFSI_HAVE_MPI=1)
endif()
set_source_files_properties(src/output_files.cpp PROPERTIES COMPILE_DEFINITIONS SPHFSI_VERSION="${PROJECT_VERSION}")
# Exact orientation predicates: every product and sum rounded on its own (no contraction to FMA).
set_source_files_properties(src/mesh_query.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

add_executable(fsi-run app/fsi_run.cpp)
target_link_libraries(fsi-run PRIVATE fsi sphfsi_warnings)
install(TARGETS fsi-run)

target_compile_options(fsi PRIVATE ${SPHFSI_FUZZ_FLAGS})  # -DSPHFSI_FUZZ=ON: libFuzzer coverage

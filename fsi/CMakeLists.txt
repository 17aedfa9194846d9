# The coupling: the only module that sees both sph/ and rigid/.
add_library(fsi src/bce_sampling.cpp src/mesh_query.cpp src/coupling.cpp src/fluid_world.cpp)
target_include_directories(fsi PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(fsi PUBLIC sph rigid PRIVATE fcl sphfsi_warnings)
# Exact orientation predicates: every product and sum rounded on its own (no contraction to FMA).
set_source_files_properties(src/mesh_query.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

# The coupling: the only module that sees both sph/ and rigid/.
add_library(fsi src/bce_sampling.cpp src/coupling.cpp src/fluid_world.cpp)
target_include_directories(fsi PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(fsi PUBLIC sph rigid PRIVATE sphfsi_warnings)

# The rigid-body module: a thin layer over Bullet (double precision). Knows nothing of SPH.
add_library(rigid src/rigid_world.cpp src/mesh.cpp src/mesh_body.cpp)
target_include_directories(rigid PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(rigid PUBLIC Eigen3::Eigen bullet_f64 PRIVATE tinyobjloader::tinyobjloader_double sphfsi_warnings)

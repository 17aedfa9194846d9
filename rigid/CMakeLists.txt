# The rigid-body module: a thin layer over Bullet (double precision). Knows nothing of SPH.
add_library(rigid src/rigid_world.cpp src/mesh.cpp src/mesh_body.cpp)
target_include_directories(rigid PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# Installed, the package's config file makes sphfsi::bullet_f64 from the consumer's Bullet.
target_link_libraries(rigid PUBLIC Eigen3::Eigen $<BUILD_INTERFACE:bullet_f64> $<INSTALL_INTERFACE:sphfsi::bullet_f64>
                      PRIVATE tinyobjloader::tinyobjloader_double $<BUILD_INTERFACE:sphfsi_warnings>)
target_compile_definitions(rigid PUBLIC ${SPHFSI_EIGEN_ABI_DEFINITIONS})  # why: CMakeLists.txt

target_compile_options(rigid PRIVATE ${SPHFSI_FUZZ_FLAGS})  # -DSPHFSI_FUZZ=ON: libFuzzer coverage

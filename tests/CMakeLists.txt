include(Catch)

add_library(test_main OBJECT test_main.cpp)
target_link_libraries(test_main PUBLIC Catch2::Catch2)

# Fast unit tests: seconds in all. Run alone with `ctest -L fast`.
add_executable(unit_tests
  test_kernels.cpp
  test_neighbor_grid.cpp
  test_conservation.cpp
  test_determinism.cpp
  test_bad_input.cpp
  test_rigid.cpp
  test_fsi.cpp
  test_mesh.cpp
)
target_link_libraries(unit_tests PRIVATE test_main sphcases fsi sphfsi_warnings Catch2::Catch2)
target_compile_definitions(unit_tests PRIVATE SPHFSI_MESH_DIR="${PROJECT_SOURCE_DIR}/meshes")
catch_discover_tests(unit_tests PROPERTIES LABELS fast)

# Validation against exact solutions: a minute or more each. `ctest -L validation`.
add_executable(validation_tests
  test_channel_flows.cpp
  test_hydrostatic.cpp
  test_buoyancy.cpp
  test_floating.cpp
  test_sphere_drop.cpp
  test_bucket.cpp
)
target_link_libraries(validation_tests PRIVATE test_main sphcases fsi sphfsi_warnings Catch2::Catch2)
target_compile_definitions(validation_tests PRIVATE SPHFSI_MESH_DIR="${PROJECT_SOURCE_DIR}/meshes")
catch_discover_tests(validation_tests PROPERTIES LABELS validation)

# The embedding demo (a user's own Bullet world with fluid added) runs and its crate floats at
# the Archimedes draft within 5% (the program's exit status).
add_test(NAME "embedding demo: crate in a user's Bullet world floats at its draft"
         COMMAND embed_bullet --end-time 1.0)
set_tests_properties("embedding demo: crate in a user's Bullet world floats at its draft"
                     PROPERTIES LABELS validation)

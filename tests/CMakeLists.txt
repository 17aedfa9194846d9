include(Catch)
# Every discovered test runs with --warn NoTests: a test whose name matches no test case (a name
# that ctest splits at a ';', say) fails instead of passing with nothing run.

add_library(test_main OBJECT test_main.cpp)
target_link_libraries(test_main PUBLIC Catch2::Catch2)
# Catch2's runner (the whole of test_main) runs no physics: -O0 compiles it in 9.5 s of CPU
# instead of 11.3 at -O1 (19.7 at -O3), and in 10.1 s instead of 22.7 in the sanitizer stage.
target_compile_options(test_main PRIVATE -O0)
# One precompiled header for the test programs, built once (test_pch) and reused by each:
# Catch2's single header and the engine's (with Eigen's and Bullet's) are most of a test
# file's compile time (test_floating.cpp: 5.2 s of CPU without it, 1.8 s with it). test_main
# does without: it defines CATCH_CONFIG_MAIN before its include. The host is an executable, so
# that its header is compiled with the test programs' flags (-fPIE).
add_executable(test_pch test_pch.cpp)
target_link_libraries(test_pch PRIVATE fsi sphfsi_warnings Catch2::Catch2)
target_precompile_headers(test_pch PRIVATE <catch2/catch.hpp> <fsi/world.hpp>)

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
  test_outflow.cpp
  test_diffusion.cpp
  test_world.cpp
  test_water_hammer.cpp
  test_particles.cpp
)
target_link_libraries(unit_tests PRIVATE test_main sphcases fsi sphfsi_warnings Catch2::Catch2)
target_precompile_headers(unit_tests REUSE_FROM test_pch)
target_compile_definitions(unit_tests PRIVATE SPHFSI_MESH_DIR="${PROJECT_SOURCE_DIR}/meshes")
# Fast tests run two at a time (ctest -j2) on two cores: OpenMP threads that spin while they
# wait would fight the other test's threads, so they sleep instead.
catch_discover_tests(unit_tests EXTRA_ARGS --warn NoTests PROPERTIES LABELS fast ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)

# Checkpoint and exact restart (fsi/checkpoint.hpp): small coupled scenes, seconds each.
add_executable(checkpoint_tests test_checkpoint.cpp)
target_link_libraries(checkpoint_tests PRIVATE test_main fsi HDF5::HDF5 sphfsi_warnings Catch2::Catch2)
target_precompile_headers(checkpoint_tests REUSE_FROM test_pch)
target_compile_definitions(checkpoint_tests PRIVATE SPHFSI_SCENES_DIR="${PROJECT_SOURCE_DIR}/demos/scenes")
catch_discover_tests(checkpoint_tests EXTRA_ARGS --warn NoTests PROPERTIES LABELS fast ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE;OMP_NUM_THREADS=1")

# Validation against exact solutions: a minute or more each. `ctest -L validation`.
add_executable(validation_tests
  test_channel_flows.cpp
  test_hydrostatic.cpp
  test_buoyancy.cpp
  test_floating.cpp
  test_sphere_drop.cpp
  test_bucket.cpp
  test_dam_break.cpp
  test_lobovsky.cpp
  test_circular_couette.cpp
  test_near_wall.cpp
  test_resolution.cpp
  test_stokes_drag.cpp
  test_leaks.cpp
  test_scene_leaks.cpp
  test_soak.cpp
)
target_link_libraries(validation_tests PRIVATE test_main sphcases fsicases fsi sphfsi_warnings Catch2::Catch2)
target_precompile_headers(validation_tests REUSE_FROM test_pch)
target_compile_definitions(validation_tests PRIVATE SPHFSI_MESH_DIR="${PROJECT_SOURCE_DIR}/meshes"
                           SPHFSI_SCENES_DIR="${PROJECT_SOURCE_DIR}/demos/scenes")
# A case below its target keeps the target (reported, [!mayfail] or CHECK_NOFAIL) and asserts
# a hard bound at the figure reached plus a margin with HARD_CHECK (tests/hard_bound.hpp),
# which prints a marker that fails the test even in a [!mayfail] case.
# Cases tagged [long] (several minutes each: the Lobovsky impact, Approach 1 on curved walls)
# carry the label `long` instead: `bash scripts/dev.sh long` runs them, outside the suite's
# 20-minute budget.
catch_discover_tests(validation_tests EXTRA_ARGS --warn NoTests TEST_SPEC "~[long]~[soak]~[.]" PROPERTIES LABELS validation
                     FAIL_REGULAR_EXPRESSION "HARD BOUND VIOLATED")
catch_discover_tests(validation_tests EXTRA_ARGS --warn NoTests TEST_SPEC "[long]" PROPERTIES LABELS long
                     FAIL_REGULAR_EXPRESSION "HARD BOUND VIOLATED")
# Soak runs (tests/test_soak.cpp): the validation cases carried far past their end, tens of
# minutes in all, outside CI. `ctest -L soak` (docs/VALIDATION.md, "Soak").
catch_discover_tests(validation_tests EXTRA_ARGS --warn NoTests TEST_SPEC "[soak]" PROPERTIES LABELS soak
                     FAIL_REGULAR_EXPRESSION "HARD BOUND VIOLATED")

# The embedding demo (a user's own Bullet world with fluid added) runs and its crate floats at
# the Archimedes draft within 5% (the program's exit status).
add_test(NAME "embedding demo: crate in a user's Bullet world floats at its draft"
         COMMAND embed_bullet --end-time 1.0)
set_tests_properties("embedding demo: crate in a user's Bullet world floats at its draft"
                     PROPERTIES LABELS validation)

# Scene files, fsi-run's output and the smoke test of every scene in demos/scenes: seconds.
add_executable(scene_tests
  test_scene.cpp
  test_output.cpp
  test_scene_smoke.cpp
  test_scene_mesh.cpp
)
target_link_libraries(scene_tests PRIVATE test_main fsi sphfsi_warnings Catch2::Catch2)
target_precompile_headers(scene_tests REUSE_FROM test_pch)
target_compile_definitions(scene_tests PRIVATE
  SPHFSI_SCENES_DIR="${PROJECT_SOURCE_DIR}/demos/scenes"
  SPHFSI_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs"
  SPHFSI_MESHES_DIR="${PROJECT_SOURCE_DIR}/meshes")
catch_discover_tests(scene_tests EXTRA_ARGS --warn NoTests PROPERTIES LABELS fast ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)

# The fsi-run command: option and scene errors, --print-scene, Ctrl-C.
add_test(NAME "fsi-run: an unknown --set path is an error"
         COMMAND fsi-run ${PROJECT_SOURCE_DIR}/demos/scenes/floating_box.json --set bodies[0].desnity=3)
set_tests_properties("fsi-run: an unknown --set path is an error" PROPERTIES LABELS fast
  PASS_REGULAR_EXPRESSION "--set bodies\\[0\\]\\.desnity=3: bodies\\[0\\]\\.desnity is not a known key \\(did you mean \"density\"\\?\\)")
# Inputs that used to abort the process (issue #10): a clear error instead.
add_test(NAME "fsi-run: a number beyond a double's range is an error, not a crash"
         COMMAND fsi-run ${PROJECT_SOURCE_DIR}/demos/scenes/floating_box.json --set end_time=1e400)
set_tests_properties("fsi-run: a number beyond a double's range is an error, not a crash" PROPERTIES LABELS fast
  PASS_REGULAR_EXPRESSION "--set end_time=1e400: end_time must be a number of magnitude below 1.8e308 \\(a double\\), got 1e400")
add_test(NAME "fsi-run: a 20-digit index is an error, not a crash"
         COMMAND fsi-run ${PROJECT_SOURCE_DIR}/demos/scenes/floating_box.json --set bodies[99999999999999999999].x=1)
set_tests_properties("fsi-run: a 20-digit index is an error, not a crash" PROPERTIES LABELS fast
  PASS_REGULAR_EXPRESSION "the index in bodies\\[99999999999999999999\\]\\.x must be below 1000000000")
add_test(NAME "fsi-run: a scene that would not fit in memory is refused with its counts"
         COMMAND fsi-run ${PROJECT_SOURCE_DIR}/demos/scenes/dam_break_box.json --set solver.spacing=0.0005)
set_tests_properties("fsi-run: a scene that would not fit in memory is refused with its counts" PROPERTIES LABELS fast
  PASS_REGULAR_EXPRESSION "solver.spacing 0.0005 gives [0-9.e+]+ fluid particles and [0-9.e+]+ markers \\(about [0-9.]+ GB\\). this machine has [0-9.]+ GB")
add_test(NAME "fsi-run: --print-scene resolves overrides"
         COMMAND fsi-run --print-scene --end-time 0.25 --threads 1 --set bodies[0].density=600)
set_tests_properties("fsi-run: --print-scene resolves overrides" PROPERTIES LABELS fast
  PASS_REGULAR_EXPRESSION "\"density\": 600.*\"end_time\": 0.25,[ \n]*\"threads\": 1")
add_test(NAME "fsi-run: SIGINT stops cleanly with exit code 130"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fsi_run_sigint.sh $<TARGET_FILE:fsi-run>
                 ${PROJECT_SOURCE_DIR}/demos/scenes/hydrostatic_tank.json ${CMAKE_CURRENT_BINARY_DIR}/sigint_out)
set_tests_properties("fsi-run: SIGINT stops cleanly with exit code 130" PROPERTIES LABELS fast)
# Checkpoints: a run stopped at T/2 and restarted continues bit for bit (bodies.csv, probes.csv,
# the last fluid frame); the last two checkpoints kept; SIGTERM / SIGHUP checkpoint and stop.
add_test(NAME "fsi-run: a dam break with a floating box restarted from a checkpoint continues bitwise"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fsi_run_restart.sh $<TARGET_FILE:fsi-run>
                 ${PROJECT_SOURCE_DIR}/demos/scenes/dam_break_box.json ${CMAKE_CURRENT_BINARY_DIR}/restart_out 0.06
                 --set solver.spacing=0.025 --set output.interval=0.01)
set_tests_properties("fsi-run: a dam break with a floating box restarted from a checkpoint continues bitwise"
                     PROPERTIES LABELS fast)
# Mesh files in a scene are relative to the scene file's directory, whatever the working
# directory (demos/scenes/bucket.json names ../../meshes/bucket.obj; run from the build tree).
add_test(NAME "fsi-run: mesh files are relative to the scene file"
         COMMAND fsi-run ${PROJECT_SOURCE_DIR}/demos/scenes/bucket.json --print-scene
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties("fsi-run: mesh files are relative to the scene file" PROPERTIES LABELS fast
  PASS_REGULAR_EXPRESSION "\"mesh\": \"[^\"]*/meshes/bucket\\.obj\"")
# The plotting scripts' reader (scripts/vtk_read.py) reads fsi-run's VTK files, raw and base64.
add_test(NAME "vtk_read.py reads fsi-run's output (raw and base64)"
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check_vtk_read.py $<TARGET_FILE:fsi-run>
                 ${PROJECT_SOURCE_DIR}/demos/scenes/floating_heave_roll.json ${CMAKE_CURRENT_BINARY_DIR}/vtk_read_out)
set_tests_properties("vtk_read.py reads fsi-run's output (raw and base64)" PROPERTIES LABELS fast)

# FCL (3 MB resident) only in a process that queries a mesh (fsi/src/mesh_bvh.hpp).
add_test(NAME "memory: FCL is loaded only for a scene with a mesh, through its module"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fcl_loaded.sh $<TARGET_FILE:fsi-run>
                 ${PROJECT_SOURCE_DIR}/demos/scenes ${CMAKE_CURRENT_BINARY_DIR}/fcl_loaded)
set_tests_properties("memory: FCL is loaded only for a scene with a mesh, through its module" PROPERTIES LABELS fast
                     ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE;OMP_NUM_THREADS=1")

# The installed package used from a project of a user's own (tests/consumer/run.sh): install,
# find_package(sphfsi), the embedding demo built with plain flags and with -march=native, and
# pkg-config. About 40 s.
add_test(NAME "install: a consumer project builds and runs against the installed package"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/consumer)
set_tests_properties("install: a consumer project builds and runs against the installed package"
                     PROPERTIES LABELS fast ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE;OMP_NUM_THREADS=1")

# Heap allocations in a step (issue #9): global operator new and delete are replaced with
# counting versions, so these tests have an executable of their own.
add_executable(alloc_tests test_alloc.cpp)
target_link_libraries(alloc_tests PRIVATE test_main fsi sphfsi_warnings Catch2::Catch2)
target_precompile_headers(alloc_tests REUSE_FROM test_pch)
target_compile_definitions(alloc_tests PRIVATE SPHFSI_SCENES_DIR="${PROJECT_SOURCE_DIR}/demos/scenes")
catch_discover_tests(alloc_tests EXTRA_ARGS --warn NoTests PROPERTIES LABELS fast ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)

if(SPHFSI_FUZZ)
  add_subdirectory(fuzz)
endif()

# The sanitizer stage's programs (scripts/sanitize.sh) as one target, so that one make builds
# them all with its jobs overlapping: goals named one by one on make's command line are built
# one after another (CMake's top-level Makefile is .NOTPARALLEL): 206 s named one by one, 170 s
# as one target (the same -O2 build, 2026-12-22, 2 cores).
add_custom_target(sanitize_stage)
add_dependencies(sanitize_stage fsi-run unit_tests scene_tests)
if(SPHFSI_FUZZ)
  add_dependencies(sanitize_stage fuzz_scene fuzz_set fuzz_obj fuzz_stl)
endif()

# MPI (issue #12): the same scene on 1-4 processes, and on 2 processes of 2 threads, ends in the
# same bytes as one process alone (tests/mpi_identical.sh).
if(SPHFSI_MPI)
  add_executable(mpi_state mpi_state.cpp)
  target_link_libraries(mpi_state PRIVATE fsi sphfsi_warnings)
  find_program(SPHFSI_MPIRUN NAMES mpirun mpiexec)
  if(SPHFSI_MPIRUN)
    add_test(NAME "mpi: a dam break with a floating box ends bitwise identical on 1, 2, 3 and 4 processes"
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_identical.sh $<TARGET_FILE:mpi_state>
                     ${PROJECT_SOURCE_DIR}/demos/scenes/dam_break_box.json 300 ${CMAKE_CURRENT_BINARY_DIR}/mpi_dam
                     --set solver.spacing=0.02)
    add_test(NAME "mpi: a periodic channel ends bitwise identical on 1, 2, 3 and 4 processes"
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_identical.sh $<TARGET_FILE:mpi_state>
                     ${PROJECT_SOURCE_DIR}/demos/scenes/poiseuille_channel.json 300 ${CMAKE_CURRENT_BINARY_DIR}/mpi_channel)
    add_test(NAME "mpi: a checkpoint of 2 processes continues bitwise on 3 processes and on one"
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_restart.sh $<TARGET_FILE:fsi-run>
                     ${PROJECT_SOURCE_DIR}/demos/scenes/dam_break_box.json ${CMAKE_CURRENT_BINARY_DIR}/mpi_restart 0.04
                     --set solver.spacing=0.02 --set output.interval=0.004)
    # Every demo scene runs on 3 processes and writes the bodies.csv and probes.csv of one.
    add_test(NAME "mpi: every demo scene runs on 3 processes with the output of one"
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_scenes.sh $<TARGET_FILE:fsi-run>
                     ${PROJECT_SOURCE_DIR}/demos/scenes ${CMAKE_CURRENT_BINARY_DIR}/mpi_scenes)
    add_test(NAME "mpi: bad input is reported once and a bad state stops every process"
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_failures.sh $<TARGET_FILE:fsi-run>
                     ${PROJECT_SOURCE_DIR}/demos/scenes/dam_break_box.json ${CMAKE_CURRENT_BINARY_DIR}/mpi_failures)
    set_tests_properties("mpi: bad input is reported once and a bad state stops every process"
                         PROPERTIES LABELS fast TIMEOUT 600)
    set_tests_properties("mpi: a dam break with a floating box ends bitwise identical on 1, 2, 3 and 4 processes"
                         "mpi: a periodic channel ends bitwise identical on 1, 2, 3 and 4 processes"
                         "mpi: a checkpoint of 2 processes continues bitwise on 3 processes and on one"
                         "mpi: every demo scene runs on 3 processes with the output of one"
                         PROPERTIES LABELS fast)
  endif()
endif()

# The sanitizer stage compiles at -O1 (scripts/sanitize.sh), but the tests' own loops (the brute
# force the neighbour lists are checked against) at -O2, as the solver's (sph/CMakeLists.txt).
if(SPHFSI_SANITIZE)
  foreach(t unit_tests scene_tests)
    target_compile_options(${t} PRIVATE -O2)
  endforeach()
endif()

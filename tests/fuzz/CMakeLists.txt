# libFuzzer targets (issue #10): -DSPHFSI_FUZZ=ON with clang, usually with
# -DSPHFSI_SANITIZE=address,undefined (scripts/sanitize.sh builds both). Every target:
#   ctest -L fuzz          fuzzes for SPHFSI_FUZZ_SECONDS (30) from its seed corpus
#                          (tests/fuzz/corpus/NAME); new inputs go to the build tree, a crash
#                          to build/tests/fuzz/artifacts/
#   ctest -L fast          replays the seed corpus once (the regression cases among the seeds)
# A longer run by hand: build/tests/fuzz/fuzz_scene -max_total_time=3600 NEWDIR tests/fuzz/corpus/scene
set(SPHFSI_FUZZ_SECONDS 30 CACHE STRING "seconds each fuzz target runs under ctest -L fuzz")

function(sphfsi_fuzz_target name corpus source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set(seeds ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus})
  set(found ${CMAKE_CURRENT_BINARY_DIR}/found/${corpus})
  file(MAKE_DIRECTORY ${found} ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
  # -timeout: one input taking longer is a hang, reported as a crash.
  set(opts -timeout=25 -rss_limit_mb=3000 -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/artifacts/${name}-)
  add_test(NAME "fuzz: ${name} for ${SPHFSI_FUZZ_SECONDS} s from its seed corpus"
           COMMAND ${name} -max_total_time=${SPHFSI_FUZZ_SECONDS} -print_final_stats=1 ${opts} ${found} ${seeds})
  set_tests_properties("fuzz: ${name} for ${SPHFSI_FUZZ_SECONDS} s from its seed corpus"
                       PROPERTIES LABELS fuzz ENVIRONMENT "OMP_NUM_THREADS=1")
  add_test(NAME "fuzz: ${name} replays its seed corpus" COMMAND ${name} -runs=0 ${opts} ${seeds})
  set_tests_properties("fuzz: ${name} replays its seed corpus" PROPERTIES LABELS fast ENVIRONMENT "OMP_NUM_THREADS=1")
endfunction()

sphfsi_fuzz_target(fuzz_scene scene fuzz_scene.cpp fsi)
target_compile_definitions(fuzz_scene PRIVATE SPHFSI_FUZZ_MESH_BASE="${PROJECT_SOURCE_DIR}/meshes")
sphfsi_fuzz_target(fuzz_set set fuzz_set.cpp fsi)
sphfsi_fuzz_target(fuzz_obj obj fuzz_mesh.cpp rigid)
target_compile_definitions(fuzz_obj PRIVATE SPHFSI_FUZZ_MESH_NAME="fuzz.obj")
sphfsi_fuzz_target(fuzz_stl stl fuzz_mesh.cpp rigid)
target_compile_definitions(fuzz_stl PRIVATE SPHFSI_FUZZ_MESH_NAME="fuzz.stl")

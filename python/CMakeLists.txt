# The Python module sphfsi (docs/PYTHON.md): importable from build/python (PYTHONPATH) and
# installed by `cmake --install` into SPHFSI_PYTHON_INSTALL_DIR under the prefix.
# NO_EXTRAS: without pybind11's link-time optimisation, whose serial link took 3.3 of the module's
# 4.1 CPU minutes (1.3 without); the engine's code is in the libraries, built without it, so
# the simulation runs the same code either way.
pybind11_add_module(sphfsi NO_EXTRAS sphfsi.cpp defs.cpp world.cpp scene.cpp)
target_link_libraries(sphfsi PRIVATE fsi sphfsi_warnings)
# The bindings only convert arguments and arrays (the simulation runs in the libraries): -O1
# compiles defs.cpp in 15.1 s of CPU instead of 19.5.
target_compile_options(sphfsi PRIVATE -O1)
set_target_properties(sphfsi PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# Debian's interpreter searches <prefix>/lib/python3.X/dist-packages for /usr/local (and
# /usr/lib/python3/dist-packages for /usr); never the multiarch CMAKE_INSTALL_LIBDIR.
set(SPHFSI_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where cmake --install puts the sphfsi module, relative to the prefix")
# The installed module finds the installed libsphfsi_*.so (a shared build) and the mesh module
# libsphfsi_mesh_bvh (fsi/src/mesh_bvh.hpp) wherever the prefix is moved.
file(RELATIVE_PATH _sphfsi_py_to_lib "/p/${SPHFSI_PYTHON_INSTALL_DIR}" "/p/${CMAKE_INSTALL_LIBDIR}")
set_target_properties(sphfsi PROPERTIES INSTALL_RPATH "$ORIGIN/${_sphfsi_py_to_lib}")
install(TARGETS sphfsi LIBRARY DESTINATION ${SPHFSI_PYTHON_INSTALL_DIR})

if(SPHFSI_BUILD_TESTS)
  # The fast tests compare a Python run with fsi-run's bit for bit and check the API; the
  # validation ones run a floating box for seconds of simulated time. One thread each, as in
  # the C++ suite's ctest -j2 (and the bitwise comparison wants the same thread count on both
  # sides).
  set(_sphfsi_py_env
      PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}
      SPHFSI_FSI_RUN=$<TARGET_FILE:fsi-run>
      SPHFSI_SCENES_DIR=${PROJECT_SOURCE_DIR}/demos/scenes
      OMP_NUM_THREADS=1 OMP_WAIT_POLICY=PASSIVE)
  set(_pytest ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider)
  set(_tests ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  # Two fast entries, so that ctest -j2 runs them side by side.
  add_test(NAME "python: the API of module sphfsi (pytest)"
           COMMAND ${_pytest} ${_tests} --ignore=${_tests}/test_floating.py)
  add_test(NAME "python: fsi-run and Python give the same floating box bit for bit (pytest)"
           COMMAND ${_pytest} ${_tests}/test_floating.py -m "not validation")
  add_test(NAME "python: floating box draft against Archimedes (pytest)"
           COMMAND ${_pytest} ${_tests}/test_floating.py -m validation)
  set_tests_properties("python: the API of module sphfsi (pytest)"
                       "python: fsi-run and Python give the same floating box bit for bit (pytest)"
                       PROPERTIES LABELS fast ENVIRONMENT "${_sphfsi_py_env}")
  # Label long (scripts/dev.sh long), outside the suite's 20 minutes: 5.6 minutes on one core,
  # the same draft as the C++ validation case "floating box settles at half its height", which
  # the fast bitwise test shows Python computes with the same engine, step for step.
  set_tests_properties("python: floating box draft against Archimedes (pytest)"
                       PROPERTIES LABELS long ENVIRONMENT "${_sphfsi_py_env}")
endif()

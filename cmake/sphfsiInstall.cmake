# `cmake --install build --prefix P`: the public headers, the libraries, fsi-run (installed by
# fsi/CMakeLists.txt), the CMake package (find_package(sphfsi 0.1 CONFIG) gives sphfsi::sph,
# sphfsi::rigid, sphfsi::fsi) and sphfsi.pc for pkg-config.
include(CMakePackageConfigHelpers)

set(SPHFSI_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/sphfsi)
foreach(lib sph rigid fsi)
  # Plain libsph, librigid, libfsi would be too generic in a shared lib directory.
  set_target_properties(${lib} PROPERTIES OUTPUT_NAME sphfsi_${lib} EXPORT_NAME ${lib}
                        VERSION ${PROJECT_VERSION}
                        SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  add_library(sphfsi::${lib} ALIAS ${lib})
  # The headers use C++20; a consumer gets at least that.
  target_compile_features(${lib} PUBLIC cxx_std_20)
  # A shared library calls its own copies of inline functions, not the consumer's (the
  # comment on SPHFSI_EIGEN_ABI_DEFINITIONS in CMakeLists.txt); also no PLT within a library.
  get_target_property(_type ${lib} TYPE)
  if(_type STREQUAL "SHARED_LIBRARY")
    target_link_options(${lib} PRIVATE LINKER:-Bsymbolic-functions)
  endif()
endforeach()

install(TARGETS sph rigid fsi EXPORT sphfsiTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(module sph rigid fsi)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${module}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          FILES_MATCHING PATTERN "*.hpp")
endforeach()
install(EXPORT sphfsiTargets NAMESPACE sphfsi:: DESTINATION ${SPHFSI_CMAKE_DIR})

# A static link also needs the libraries' private dependencies (tinyobjloader, OpenMP, HDF5;
# FCL is in the module libsphfsi_mesh_bvh, loaded at run time: fsi/CMakeLists.txt).
if(BUILD_SHARED_LIBS)
  set(SPHFSI_STATIC_LIBS OFF)
else()
  set(SPHFSI_STATIC_LIBS ON)
endif()
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/sphfsiConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/sphfsiConfig.cmake INSTALL_DESTINATION ${SPHFSI_CMAKE_DIR})
# 0.x: a minor version may break the API, so 0.1 takes 0.1.y only.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/sphfsiConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sphfsiConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/sphfsiConfigVersion.cmake
              ${CMAKE_CURRENT_LIST_DIR}/sphfsiBulletF64.cmake
        DESTINATION ${SPHFSI_CMAKE_DIR})

# sphfsi.pc: relative to its own directory (${pcfiledir}), since the prefix is chosen at
# install time (--prefix), after configure.
file(RELATIVE_PATH SPHFSI_PC_TO_PREFIX "/p/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/p")
string(REGEX REPLACE "/$" "" SPHFSI_PC_TO_PREFIX "${SPHFSI_PC_TO_PREFIX}")
string(REPLACE ";" " -D" SPHFSI_PC_DEFINITIONS "-D${SPHFSI_EIGEN_ABI_DEFINITIONS}")
# The runpath: the loader of the mesh module looks for it in ${libdir} (fsi/src/mesh_bvh.hpp).
set(SPHFSI_PC_LIBS "-L\${libdir} -Wl,-rpath,\${libdir} -lsphfsi_fsi -lsphfsi_rigid -lsphfsi_sph")
set(SPHFSI_PC_PRIVATE_LIBS "-ltinyobjloader_double ${OpenMP_CXX_FLAGS}")
foreach(_lib IN LISTS CMAKE_DL_LIBS)  # dlopen (the mesh module)
  string(APPEND SPHFSI_PC_PRIVATE_LIBS " -l${_lib}")
endforeach()
# HDF5 (checkpoints): Debian keeps it outside the linker's default path; its full paths.
string(REPLACE ";" " " SPHFSI_PC_HDF5_LIBS "${HDF5_C_LIBRARIES}")
string(APPEND SPHFSI_PC_PRIVATE_LIBS " ${SPHFSI_PC_HDF5_LIBS}")
if(SPHFSI_MPI)  # MPI (the domain decomposition): its full paths too
  string(REPLACE ";" " " SPHFSI_PC_MPI_LIBS "${MPI_C_LIBRARIES}")
  string(APPEND SPHFSI_PC_PRIVATE_LIBS " ${SPHFSI_PC_MPI_LIBS}")
endif()
if(SPHFSI_STATIC_LIBS)
  string(APPEND SPHFSI_PC_LIBS " ${SPHFSI_PC_PRIVATE_LIBS}")
  set(SPHFSI_PC_PRIVATE_LIBS "")
endif()
configure_file(${CMAKE_CURRENT_LIST_DIR}/sphfsi.pc.in ${CMAKE_CURRENT_BINARY_DIR}/sphfsi.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sphfsi.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# A program of a user's own, built against the installed package (tests/consumer/run.sh): the
# embedding demo, copied from demos/embed_bullet.cpp at test time so that it follows the API.
#   cmake -S tests/consumer -B B -DCMAKE_PREFIX_PATH=<install prefix> -DSPHFSI_EXAMPLE=<file.cpp>
cmake_minimum_required(VERSION 3.22)
project(sphfsi_consumer LANGUAGES CXX)

if(NOT EXISTS "${SPHFSI_EXAMPLE}")
  message(FATAL_ERROR "SPHFSI_EXAMPLE must name the program to build (demos/embed_bullet.cpp); got '${SPHFSI_EXAMPLE}'")
endif()
find_package(sphfsi 0.1 CONFIG REQUIRED)

configure_file(${SPHFSI_EXAMPLE} ${CMAKE_CURRENT_BINARY_DIR}/embed_bullet.cpp COPYONLY)
add_executable(embed_bullet ${CMAKE_CURRENT_BINARY_DIR}/embed_bullet.cpp)
target_link_libraries(embed_bullet PRIVATE sphfsi::fsi)

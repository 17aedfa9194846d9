# Scene builders shared by the demos, the benchmark and the tests.
add_library(sphcases STATIC cases/channel.cpp cases/tank.cpp cases/dam_break.cpp cases/leaks.cpp)
target_include_directories(sphcases PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sphcases PUBLIC sph PRIVATE sphfsi_warnings)

# Scene builders with coupled bodies (need fsi).
add_library(fsicases STATIC cases/body_tank.cpp)
target_include_directories(fsicases PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fsicases PUBLIC sphcases fsi PRIVATE sphfsi_warnings)

add_executable(poiseuille_demo poiseuille_demo.cpp)
target_link_libraries(poiseuille_demo PRIVATE sphcases sphfsi_warnings)

add_executable(bench_dam_break bench_dam_break.cpp)
target_link_libraries(bench_dam_break PRIVATE sphcases fsi sphfsi_warnings)

# The embedding example: a user's own Bullet world with fluid added (run by the tests).
add_executable(embed_bullet embed_bullet.cpp)
target_link_libraries(embed_bullet PRIVATE fsi sphfsi_warnings)

# Pressure noise with and without density diffusion (docs/VALIDATION.md).
add_executable(pressure_noise pressure_noise.cpp)
target_link_libraries(pressure_noise PRIVATE sphcases sphfsi_warnings)

# Violent 3D dam breaks: fluid that gets into or through the walls (docs/VALIDATION.md).
add_executable(leak_study leak_study.cpp)
target_link_libraries(leak_study PRIVATE sphcases sphfsi_warnings)

# Resolution studies: submerged cube and sphere, floating box, 3D (docs/VALIDATION.md).
add_executable(resolution_study resolution_study.cpp)
target_link_libraries(resolution_study PRIVATE fsicases sphfsi_warnings)

# The MPI domain decomposition's scaling (docs/SCALE_OUT.md): mpirun -np P bench_mpi.
if(SPHFSI_MPI)
  add_executable(bench_mpi bench_mpi.cpp)
  target_link_libraries(bench_mpi PRIVATE sphcases fsi sphfsi_warnings)
endif()

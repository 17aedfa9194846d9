# The double-precision Bullet of Debian as one INTERFACE target, for the build (bullet_f64) and
# for consumers of the installed package (sphfsi::bullet_f64, made by sphfsiConfig.cmake): one
# definition, so that both compile Bullet's headers with BT_USE_DOUBLE_PRECISION (without it
# btVector3 is made of floats and a btDiscreteDynamicsWorld handed to the library is misread).
# Needs find_package(Bullet CONFIG CONFIGS BulletConfig-float64.cmake) first. That config also
# lists BulletInverseDynamics-float64, which is not shipped, so the libraries are named here.
function(sphfsi_add_bullet_f64 name)
  if(NOT BULLET_FOUND OR NOT BULLET_DEFINITIONS MATCHES "BT_USE_DOUBLE_PRECISION")
    message(FATAL_ERROR "sphfsi needs the double-precision Bullet (BulletConfig-float64.cmake, "
                        "Debian package libbullet-dev); found: '${Bullet_CONFIG}'")
  endif()
  add_library(${name} INTERFACE ${ARGN})
  target_include_directories(${name} SYSTEM INTERFACE "${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR}")
  target_compile_definitions(${name} INTERFACE BT_USE_DOUBLE_PRECISION)
  target_link_libraries(${name} INTERFACE BulletDynamics-float64 BulletCollision-float64 LinearMath-float64)
endfunction()

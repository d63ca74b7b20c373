# verify/ is shared by several workstreams: every .cpp here is part of mcv_verify.
file(GLOB MCV_VERIFY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
find_package(SUNDIALS REQUIRED)
pkg_check_modules(LAPACKE REQUIRED IMPORTED_TARGET lapacke)
find_package(LAPACK REQUIRED)
add_library(mcv_verify ${MCV_VERIFY_SOURCES})
mcverify_module(mcv_verify)
target_include_directories(mcv_verify SYSTEM PRIVATE /usr/include/suitesparse)
target_link_libraries(mcv_verify
  PUBLIC mcv_core Threads::Threads
  PRIVATE PkgConfig::LAPACKE ${LAPACK_LIBRARIES}
          SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared SUNDIALS::sunlinsoldense_shared
          SUNDIALS::sunlinsolklu_shared SUNDIALS::sunmatrixdense_shared SUNDIALS::sunmatrixsparse_shared
          SUNDIALS::sunnonlinsolfixedpoint_shared)
# signature.cpp: Ed25519 certificate signatures.
target_link_libraries(mcv_verify PRIVATE OpenSSL::Crypto)
if(TARGET mcv_lang)
  target_link_libraries(mcv_verify PUBLIC mcv_lang)
endif()
# linear_systems.cpp: balancing (TB01ID) and the staircase form (AB01ND) of SLICOT (Debian libslicot-dev; Fortran,
# no header: the prototypes are declared there).
find_library(SLICOT_LIBRARY NAMES slicot REQUIRED)
target_link_libraries(mcv_verify PRIVATE ${SLICOT_LIBRARY})

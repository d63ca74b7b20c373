cmake_minimum_required(VERSION 3.25)
project(mcverify VERSION 0.1.0 LANGUAGES C CXX)

# C++17 throughout: Simbody 3.7 headers do not compile as C++20 (see PITFALLS.md).
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# Release-grade: -O2 (CMake's Release default is -O3; we pin -O2) and warnings on.
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
add_compile_options(-Wall -Wextra)

set(MCVERIFY_VERSION ${PROJECT_VERSION})

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(CURL REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(GTest REQUIRED)
find_package(SUNDIALS REQUIRED)

# Link-order rule: libSimTKmath (Simbody 3.7) embeds and exports an old SUNDIALS NVector (N_VNew_Serial,
# N_VScaleAddMulti, ...). The dynamic linker binds every such symbol to the first library in the executable's
# NEEDED list that defines it, so when Simbody's libraries come first our CVODE 6 builds vectors with SimTK's
# NVector and crashes inside CVode. Every executable therefore links the SUNDIALS libraries before anything else
# (verify/ensemble.cpp also checks the binding at run time and refuses to integrate when it is wrong).
set(MCV_SUNDIALS_LIBRARIES
    SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared SUNDIALS::sunlinsoldense_shared
    SUNDIALS::sunlinsolklu_shared SUNDIALS::sunmatrixdense_shared SUNDIALS::sunmatrixsparse_shared
    SUNDIALS::sunnonlinsolfixedpoint_shared)
# (CMake reorders target_link_libraries items after the static libraries that need them, so the SUNDIALS files go
# in as link options, which precede every library on the command line.)
function(mcverify_executable name)
  add_executable(${name} ${ARGN})
  set(files)
  foreach(lib ${MCV_SUNDIALS_LIBRARIES})
    list(APPEND files "$<TARGET_LINKER_FILE:${lib}>")
  endforeach()
  # --no-as-needed: at the front no symbol is needed yet, and the linker would drop them.
  target_link_options(${name} PRIVATE "LINKER:--push-state,--no-as-needed" ${files} "LINKER:--pop-state")
endfunction()

enable_testing()

# A module target with the project-wide include root (#include "core/error.h").
function(mcverify_module name)
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
endfunction()

# Simbody rule (PITFALLS.md): every target that includes Simbody headers undefines NDEBUG.
function(mcverify_uses_simbody name)
  target_compile_options(${name} PRIVATE -UNDEBUG)
  target_include_directories(${name} SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})
  target_link_libraries(${name} PRIVATE SimTKsimbody)
endfunction()

# Tests: one executable per module folder, labelled by module, run by ctest.
include(GoogleTest)
function(mcverify_test module name)
  mcverify_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} PROPERTIES LABELS ${module} DISCOVERY_TIMEOUT 60
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endfunction()

# Sanitizer builds (`make sanitize`): every target of this build instrumented, e.g. "address,undefined" or
# "thread". Libraries from Debian (Simbody, SUNDIALS, ...) are not; see ASAN_OPTIONS in the Makefile.
set(MCVERIFY_SANITIZE "" CACHE STRING "Sanitizers for every target (address,undefined | thread); empty: none")
if(MCVERIFY_SANITIZE)
  add_compile_options(-fsanitize=${MCVERIFY_SANITIZE} -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=${MCVERIFY_SANITIZE})
  if(MCVERIFY_SANITIZE MATCHES "undefined")
    # A UB report fails the test (it aborts) instead of printing and going on.
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
endif()

# libFuzzer targets (fuzz/, `make fuzz`): clang only; the whole build gets coverage instrumentation and
# AddressSanitizer + UndefinedBehaviorSanitizer.
option(MCVERIFY_FUZZ "Build the libFuzzer targets (fuzz/); needs clang" OFF)
if(MCVERIFY_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MCVERIFY_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -gline-tables-only)
  add_link_options(-fsanitize=address,undefined)
endif()

# Benchmarks are built by `make bench` (MCVERIFY_BUILD_BENCHMARKS=ON), not by `make test`, to keep CI short.
option(MCVERIFY_BUILD_BENCHMARKS "Build the performance benchmarks (benchmarks/)" OFF)

# benchmarks/harness is the benchmark harness library (`mcverify bench`), always built, before the CLI that links it.
foreach(dir core lang verify models geometry controllers exec bridge synth reports benchmarks/harness cli)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
add_subdirectory(tests)
if(MCVERIFY_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(MCVERIFY_FUZZ)
  add_subdirectory(fuzz)
endif()

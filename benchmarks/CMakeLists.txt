# Performance benchmarks: one folder per area, each with its own CMakeLists.txt and run.sh (see run.sh).
find_package(benchmark REQUIRED)
file(GLOB MCV_BENCHMARK_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${MCV_BENCHMARK_DIRS})
  # harness/ is the `mcverify bench` library, added by the top-level CMakeLists.txt.
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt AND NOT dir MATCHES "/harness$")
    add_subdirectory(${dir})
  endif()
endforeach()

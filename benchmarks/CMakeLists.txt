# Performance benchmarks: one folder per area, each with its own CMakeLists.txt and run.sh (see run.sh).
find_package(benchmark REQUIRED)
file(GLOB MCV_BENCHMARK_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${MCV_BENCHMARK_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

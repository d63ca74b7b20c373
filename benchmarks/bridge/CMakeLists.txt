# Bridge benchmark: loopback round trip and deadline misses at 1 kHz (see bridge_bench.cpp, run.sh).
if(NOT TARGET mcv_bridge)
  return()
endif()
mcverify_executable(bridge_bench bridge_bench.cpp)
target_link_libraries(bridge_bench PRIVATE mcv_bridge Threads::Threads)
set_target_properties(bridge_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

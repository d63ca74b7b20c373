# The benchmark harness: its parts (harness_test) and `mcverify bench` end to end (bench_cli_test, which runs real
# syntheses, real `mpirun` ranks and a real SIGINT).
if(TARGET mcv_bench)
  mcverify_test(bench bench_harness_test harness_test.cc)
  target_link_libraries(bench_harness_test PRIVATE mcv_bench)
endif()
if(TARGET mcverify)
  # One ctest test for the whole executable (not one per TEST): its tests compare against one reference run,
  # made once per process.
  mcverify_executable(bench_cli_test bench_cli_test.cc)
  target_link_libraries(bench_cli_test PRIVATE GTest::gtest GTest::gtest_main)
  add_test(NAME BenchCli COMMAND bench_cli_test WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(BenchCli PROPERTIES LABELS bench)
  target_include_directories(bench_cli_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/cli)
  target_link_libraries(bench_cli_test PRIVATE mcv_core)
  target_compile_definitions(bench_cli_test PRIVATE MCVERIFY_BIN="$<TARGET_FILE:mcverify>")
  add_dependencies(bench_cli_test mcverify)
endif()

# Runs the built mcverify executable on JSON cases (the path comes in as a compile definition).
if(TARGET mcverify)
  mcverify_test(cli cli_riccati_test riccati_cli_test.cc)
  target_link_libraries(cli_riccati_test PRIVATE mcv_core)
  target_compile_definitions(cli_riccati_test PRIVATE MCVERIFY_BIN="$<TARGET_FILE:mcverify>")
  add_dependencies(cli_riccati_test mcverify)
endif()

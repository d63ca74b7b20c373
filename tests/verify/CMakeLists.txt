# One test executable per tests/verify/<name>_test.cc, so workstreams do not break each other's builds.
file(GLOB MCV_VERIFY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${MCV_VERIFY_TESTS})
  get_filename_component(stem ${src} NAME_WE)
  mcverify_test(verify verify_${stem} ${src})
  target_link_libraries(verify_${stem} PRIVATE mcv_verify)
endforeach()

# One test executable per tests/lang/<name>_test.cc.
file(GLOB MCV_LANG_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${MCV_LANG_TESTS})
  get_filename_component(stem ${src} NAME_WE)
  mcverify_test(lang lang_${stem} ${src})
  target_link_libraries(lang_${stem} PRIVATE mcv_lang Threads::Threads)
endforeach()

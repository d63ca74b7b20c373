# One test executable per tests/models/<name>_test.cc, each against the real Simbody plant.
file(GLOB MCV_MODELS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${MCV_MODELS_TESTS})
  get_filename_component(stem ${src} NAME_WE)
  mcverify_test(models models_${stem} ${src})
  target_link_libraries(models_${stem} PRIVATE mcv_models)
endforeach()

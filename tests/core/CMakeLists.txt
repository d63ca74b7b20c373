mcverify_test(core core_test io_test.cc interrupt_test.cc suggest_test.cc)
target_link_libraries(core_test PRIVATE mcv_core)

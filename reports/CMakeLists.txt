file(GLOB MCV_REPORTS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(mcv_reports ${MCV_REPORTS_SOURCES})
mcverify_module(mcv_reports)
target_link_libraries(mcv_reports PUBLIC mcv_core PRIVATE fmt::fmt)

# libFuzzer targets (configured only with -DMCVERIFY_FUZZ=ON and clang; `make fuzz` builds and runs them).
# One executable per input format; each links the library that parses the format, nothing mocked.
function(mcverify_fuzzer name src)
  mcverify_executable(${name} ${src} fuzz_util.h)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARGN})
  list(APPEND MCV_FUZZERS ${name})
  set(MCV_FUZZERS ${MCV_FUZZERS} PARENT_SCOPE)
endfunction()

mcverify_fuzzer(fuzz_lang fuzz_lang.cc mcv_lang)
mcverify_fuzzer(fuzz_expression fuzz_expression.cc mcv_lang)
# The extractor alone (synth/extract.cpp needs only fmt and core): mcv_synth would pull in the whole pipeline.
mcverify_fuzzer(fuzz_extract fuzz_extract.cc mcv_core fmt::fmt)
target_sources(fuzz_extract PRIVATE ${PROJECT_SOURCE_DIR}/synth/extract.cpp)
mcverify_fuzzer(fuzz_invariance_spec fuzz_invariance_spec.cc mcv_verify)
mcverify_fuzzer(fuzz_certificate fuzz_certificate.cc mcv_verify)
mcverify_fuzzer(fuzz_task_spec fuzz_task_spec.cc mcv_exec)

add_custom_target(fuzzers DEPENDS ${MCV_FUZZERS})

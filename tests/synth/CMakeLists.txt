# cpp-httplib from Debian is a compiled library whose class layout depends on the feature macros in its
# pkg-config Cflags (OpenSSL, zlib, brotli): use them, never the bare header.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

mcverify_test(synth synth_test
  test_servers.cc
  llm_client_test.cc
  replay_test.cc
  extract_test.cc
  prompt_test.cc)
target_link_libraries(synth_test PRIVATE mcv_synth mcv_core PkgConfig::HTTPLIB Threads::Threads fmt::fmt)

# The design compiler: real lang, real templates, real Simbody.
mcverify_test(synth synth_design_compiler_test design_compiler_test.cc)
target_link_libraries(synth_design_compiler_test PRIVATE mcv_synth mcv_exec mcv_lang fmt::fmt)

# The pipeline end to end: builtin designer, replay, and the LLM client against a scripted server on 127.0.0.1,
# on real Simbody with real CVODE.
mcverify_test(synth synth_synthesize_test synthesize_test.cc test_servers.cc)
target_link_libraries(synth_synthesize_test PRIVATE mcv_synth mcv_exec PkgConfig::HTTPLIB Threads::Threads fmt::fmt)

# The gate's re-deriving checker against forged certificates, on real Simbody and CVODE.
mcverify_test(synth synth_gate_test gate_test.cc)
target_link_libraries(synth_gate_test PRIVATE mcv_synth mcv_exec fmt::fmt)

# The repair loop (issue 15): a faulty designer (synth/faults.h) served on 127.0.0.1, stubborn and repairing,
# through the whole pipeline on real Simbody and CVODE.
mcverify_test(synth synth_repair_test repair_test.cc test_servers.cc)
target_link_libraries(synth_repair_test PRIVATE mcv_synth mcv_exec PkgConfig::HTTPLIB Threads::Threads fmt::fmt)

# The actuator_limits obligation on the builtin designer's balance design, real Simbody and CVODE.
mcverify_test(synth synth_actuator_limits_test actuator_limits_test.cc)
target_link_libraries(synth_actuator_limits_test PRIVATE mcv_synth mcv_exec fmt::fmt)

# Scene uncertainty: the run obligations sampling the scene with the initial state (real Simbody plants per sample).
mcverify_test(synth synth_scene_uncertainty_test scene_uncertainty_test.cc)
target_link_libraries(synth_scene_uncertainty_test PRIVATE mcv_synth mcv_exec fmt::fmt)

# The builtin designer's door design from the conversation alone (real Simbody rollouts).
mcverify_test(synth synth_door_design_test door_design_test.cc)
target_link_libraries(synth_door_design_test PRIVATE mcv_synth mcv_exec fmt::fmt)

# The builtin designer's pick-and-place design from the conversation alone, and the whole pipeline certified and
# executed on a copy of the task with fewer samples (real Simbody, FCL, Ipopt; slow: minutes).
# Its own TIMEOUT: the end-to-end test runs several 12 s MPC + SafeController runs.
mcverify_executable(synth_pick_place_design_test pick_place_design_test.cc)
target_link_libraries(synth_pick_place_design_test PRIVATE mcv_synth mcv_exec fmt::fmt GTest::gtest GTest::gtest_main)
gtest_discover_tests(synth_pick_place_design_test PROPERTIES LABELS synth TIMEOUT 3000 DISCOVERY_TIMEOUT 60
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# The wiping design (issue 11): certified on tasks/wipe.yaml and run beside the position-controlled baseline.
mcverify_test(synth synth_wipe_design_test wipe_design_test.cc)
target_link_libraries(synth_wipe_design_test PRIVATE mcv_synth mcv_exec fmt::fmt)

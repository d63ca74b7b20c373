# The synthesis pipeline: chat sources (LLM client over libcurl, replay), transcripts, response cache,
# block extraction and prompt rendering, the design compiler, certification of compiled designs, the dialogues
# and the synthesis pipeline.
add_library(mcv_synth
  chat.cpp
  transcript.cpp
  cache.cpp
  llm_provider.cpp
  llm_client.cpp
  replay.cpp
  extract.cpp
  prompt.cpp
  design.cpp
  design_compiler.cpp
  certify.cpp
  synthesize.cpp
  report_facts.cpp
  builtin_designer.cpp
  builtin_door.cpp
  builtin_pick_place.cpp
  task_words.cpp
  builtin_wipe.cpp
  faults.cpp)
mcverify_module(mcv_synth)
target_link_libraries(mcv_synth PUBLIC mcv_core mcv_lang mcv_controllers mcv_exec mcv_verify mcv_reports nlohmann_json::nlohmann_json PRIVATE CURL::libcurl fmt::fmt)
# Prompt texts are data: found at run time under this folder unless MCVERIFY_DATA_DIR overrides it.
target_compile_definitions(mcv_synth PRIVATE MCVERIFY_PROMPTS_DIR="${PROJECT_SOURCE_DIR}/prompts")

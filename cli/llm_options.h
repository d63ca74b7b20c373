#pragma once
// The --llm-* options that synthesize and llm-check share, and the LlmConfig they make: the environment first
// (synth::LlmConfig::from_environment), the flags on top. Keys come from the environment only (never a flag, so
// they stay out of shell histories and process lists).

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

#include "synth/llm_client.h"
#include "synth/llm_provider.h"

namespace mcv::cli {

struct LlmFlags {
  std::string provider, base_url, model, api_version, reasoning_effort;
  double temperature = 0.0;
  std::int64_t seed = 0;
  int max_tokens = 0;
  CLI::Option* temperature_opt = nullptr;
  CLI::Option* seed_opt = nullptr;
  CLI::Option* max_tokens_opt = nullptr;
};

inline void add_llm_options(CLI::App& sub, LlmFlags& f) {
  std::string profiles;
  for (const synth::ProviderProfile& p : synth::provider_profiles()) profiles += "\n  " + p.name + ": " + p.summary;
  sub.add_option("--llm-provider", f.provider,
                 "provider profile (overrides MCVERIFY_LLM_PROVIDER; default generic):" + profiles);
  sub.add_option("--llm-base-url", f.base_url,
                 "LLM endpoint base URL (overrides MCVERIFY_LLM_BASE_URL; default: the profile's)");
  sub.add_option("--llm-model", f.model, "LLM model name, Azure: the deployment (overrides MCVERIFY_LLM_MODEL)");
  sub.add_option("--llm-api-version", f.api_version,
                 "api-version query parameter of the azure profile (overrides MCVERIFY_LLM_API_VERSION)");
  f.temperature_opt = sub.add_option("--llm-temperature", f.temperature,
                                     "sampling temperature in [0, 2] (default: 0 for generic and local servers; "
                                     "none sent for openai and azure, whose reasoning models accept only their own)");
  f.seed_opt = sub.add_option("--llm-seed", f.seed, "seed sent with every request (default: none)");
  f.max_tokens_opt = sub.add_option("--llm-max-tokens", f.max_tokens,
                                    "token limit of each answer, sent as max_tokens or max_completion_tokens per "
                                    "profile (default: none)");
  sub.add_option("--llm-reasoning-effort", f.reasoning_effort,
                 "reasoning_effort for reasoning models: none, minimal, low, medium, high (default: not sent)");
}

// Throws InputError naming the setting when the result is unusable.
inline synth::LlmConfig llm_config_from(const LlmFlags& f) {
  synth::LlmConfig c = synth::LlmConfig::from_environment(nullptr, f.provider);
  if (!f.base_url.empty()) c.base_url = f.base_url;
  if (!f.model.empty()) c.model = f.model;
  if (!f.api_version.empty()) c.api_version = f.api_version;
  if (!f.reasoning_effort.empty()) c.reasoning_effort = f.reasoning_effort;
  if (f.temperature_opt && f.temperature_opt->count() > 0) c.temperature = f.temperature;
  if (f.seed_opt && f.seed_opt->count() > 0) c.seed = f.seed;
  if (f.max_tokens_opt && f.max_tokens_opt->count() > 0) c.max_tokens = f.max_tokens;
  c.validate();
  return c;
}

}  // namespace mcv::cli

#pragma once
// Provider profiles of the LLM client: how one family of OpenAI-compatible servers wants to be addressed. A
// profile is data (one row of a table, llm_provider.cpp); the client never asks which provider it talks to.
//
//   URL      base_url + path + ("?" + query when the profile has one); "{model}" in the path is the URL-escaped
//            model (Azure: the deployment name), "{api_version}" in the query the configured API version.
//   Auth     auth_header + key, sent only when a key is set ("Authorization: Bearer KEY" or "api-key: KEY").
//   Defaults which parameters are sent when the user set none: default_temperature (nullopt: the provider's own
//            default applies and none is sent; reasoning models accept only their default), and the name of the
//            token-limit field ("max_tokens", or "max_completion_tokens" where the API requires it).
//   Keys     after MCVERIFY_LLM_API_KEY the profile's own key variables, in order. Local servers take none: a
//            hosted service's key (OPENAI_API_KEY) is never sent to a loopback server by accident.
//
// Profiles: generic (today's behaviour: temperature 0 always sent, max_tokens, OPENAI_API_KEY), openai, azure,
// ollama, vllm, llamacpp.

#include <optional>
#include <string>
#include <vector>

namespace mcv::synth {

struct ProviderProfile {
  std::string name;
  std::string summary;            // one line for --help and llm-check
  std::string default_base_url;   // empty: the user must give one (Azure: https://RESOURCE.openai.azure.com)
  std::string path;               // appended to the base URL; may hold {model}
  std::string query;              // "" or e.g. "api-version={api_version}"
  std::string default_api_version;  // for {api_version}; empty when the query has none
  std::string auth_header;        // "Authorization: Bearer " or "api-key: " (the key follows)
  std::optional<double> default_temperature;  // sent when the user set no temperature
  std::string token_limit_field;  // "max_tokens" | "max_completion_tokens"
  std::vector<std::string> key_variables;       // environment variables tried after MCVERIFY_LLM_API_KEY
  std::vector<std::string> base_url_variables;  // tried after MCVERIFY_LLM_BASE_URL

  bool needs_api_version() const { return query.find("{api_version}") != std::string::npos; }
};

// Every profile, "generic" first.
const std::vector<ProviderProfile>& provider_profiles();

// The profile named `name`. Throws InputError listing the known names (and the closest one) otherwise.
const ProviderProfile& provider_profile(const std::string& name);

// "generic, openai, azure, ollama, vllm, llamacpp".
std::string provider_names();

// The chat-completions URL of `profile` for `base_url` (trailing slashes dropped), `model` and `api_version`.
std::string provider_endpoint(const ProviderProfile& profile, const std::string& base_url, const std::string& model,
                              const std::string& api_version);

// The other name of the token-limit field ("max_tokens" <-> "max_completion_tokens"), else "".
std::string token_limit_alias(const std::string& field);

}  // namespace mcv::synth

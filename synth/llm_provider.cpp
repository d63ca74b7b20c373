#include "synth/llm_provider.h"

#include <curl/curl.h>

#include <vector>

#include "core/error.h"
#include "core/suggest.h"

namespace mcv::synth {

namespace {

constexpr const char* kBearer = "Authorization: Bearer ";
constexpr const char* kChat = "/chat/completions";

std::vector<ProviderProfile> make_profiles() {
  return {
      {"generic", "any OpenAI-compatible server, as before profiles existed: temperature 0 always sent, max_tokens",
       "https://api.openai.com/v1", kChat, "", "", kBearer, 0.0, "max_tokens", {"OPENAI_API_KEY"}, {}},
      {"openai", "api.openai.com: only the parameters you set are sent, the limit as max_completion_tokens",
       "https://api.openai.com/v1", kChat, "", "", kBearer, std::nullopt, "max_completion_tokens",
       {"OPENAI_API_KEY"}, {}},
      {"azure", "Azure OpenAI: {base}/openai/deployments/{model}/chat/completions?api-version=V, api-key header",
       "", "/openai/deployments/{model}/chat/completions", "api-version={api_version}", "2024-10-21", "api-key: ",
       std::nullopt, "max_completion_tokens", {"AZURE_OPENAI_API_KEY"}, {"AZURE_OPENAI_ENDPOINT"}},
      {"ollama", "Ollama's OpenAI-compatible API on 127.0.0.1:11434, no key", "http://127.0.0.1:11434/v1", kChat, "",
       "", kBearer, 0.0, "max_tokens", {}, {}},
      {"vllm", "vLLM's OpenAI-compatible server on 127.0.0.1:8000 (key only when started with --api-key)",
       "http://127.0.0.1:8000/v1", kChat, "", "", kBearer, 0.0, "max_tokens", {}, {}},
      {"llamacpp", "llama.cpp server on 127.0.0.1:8080 (key only when started with --api-key)",
       "http://127.0.0.1:8080/v1", kChat, "", "", kBearer, 0.0, "max_tokens", {}, {}},
  };
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (auto pos = s.find(from); pos != std::string::npos; pos = s.find(from, pos + to.size()))
    s.replace(pos, from.size(), to);
  return s;
}

std::string url_escape(const std::string& s) {
  char* e = curl_easy_escape(nullptr, s.c_str(), static_cast<int>(s.size()));
  if (!e) throw ServiceError("libcurl: cannot URL-escape \"" + s + "\"");
  std::string out(e);
  curl_free(e);
  return out;
}

}  // namespace

const std::vector<ProviderProfile>& provider_profiles() {
  static const std::vector<ProviderProfile> profiles = make_profiles();
  return profiles;
}

std::string provider_names() {
  std::string out;
  for (const ProviderProfile& p : provider_profiles()) out += (out.empty() ? "" : ", ") + p.name;
  return out;
}

const ProviderProfile& provider_profile(const std::string& name) {
  std::vector<std::string> names;
  for (const ProviderProfile& p : provider_profiles()) {
    if (p.name == name) return p;
    names.push_back(p.name);
  }
  const std::string hint = did_you_mean(name, names);
  throw InputError("LLM provider \"" + name + "\": expected one of " + provider_names() +
                   (hint.empty() ? "" : " (" + hint + ")") + " (set MCVERIFY_LLM_PROVIDER or --llm-provider)");
}

std::string provider_endpoint(const ProviderProfile& profile, const std::string& base_url, const std::string& model,
                              const std::string& api_version) {
  std::string base = base_url;
  while (!base.empty() && base.back() == '/') base.pop_back();
  std::string url = base + replace_all(profile.path, "{model}", url_escape(model));
  if (!profile.query.empty()) url += "?" + replace_all(profile.query, "{api_version}", url_escape(api_version));
  return url;
}

std::string token_limit_alias(const std::string& field) {
  if (field == "max_tokens") return "max_completion_tokens";
  if (field == "max_completion_tokens") return "max_tokens";
  return "";
}

}  // namespace mcv::synth

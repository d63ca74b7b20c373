#pragma once
// A response cache for chat completions: one JSON file per request under a folder, named by the SHA-256 of the
// canonical request JSON, written atomically. Identical requests (the same body as sent: model, messages and every
// parameter sent, e.g. temperature, seed, the token limit) are answered from disk without contacting the server.
// Only accepted answers are stored (never one cut off by the token limit). Files hold no credentials.

#include <optional>
#include <string>

#include "core/io.h"

namespace mcv::synth {

class ResponseCache {
 public:
  // Creates `dir` (and parents) if needed; throws InputError naming it when that fails.
  explicit ResponseCache(std::string dir);

  // SHA-256 (hex) of canonical_json(request). `request` is the request body as sent (LlmClient::cache_request):
  // {"model", "messages", and the parameters that were sent}.
  static std::string key(const Json& request);

  // The cached answer for `key`, if any. Throws InputError naming the file when it exists but is corrupt
  // (not JSON, or its recorded key differs): delete the file to refetch.
  std::optional<std::string> lookup(const std::string& key) const;

  // Stores `response` for `request` under key(request), atomically (core/io.h write_file_atomic).
  void store(const Json& request, const std::string& response) const;

  // dir/<key>.json
  std::string path_of(const std::string& key) const;
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
};

}  // namespace mcv::synth

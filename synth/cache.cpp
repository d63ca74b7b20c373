#include "synth/cache.h"

#include <chrono>
#include <filesystem>

#include "core/error.h"
#include "core/hash.h"
#include "synth/chat.h"
#include "synth/transcript.h"

namespace mcv::synth {

ResponseCache::ResponseCache(std::string dir) : dir_(std::move(dir)) {
  require(!dir_.empty(), "response cache: the cache folder must not be empty");
  make_directories(dir_);
}

std::string ResponseCache::key(const Json& request) { return sha256_hex(canonical_json(request)); }

std::string ResponseCache::path_of(const std::string& key) const {
  return (std::filesystem::path(dir_) / (key + ".json")).string();
}

std::optional<std::string> ResponseCache::lookup(const std::string& key) const {
  const std::string path = path_of(key);
  if (!std::filesystem::exists(path)) return std::nullopt;
  Json j;
  try {
    j = read_json_file(path);
  } catch (const InputError& e) {
    throw InputError(std::string(e.what()) + " (corrupt response-cache entry: delete it to refetch)");
  }
  if (!j.is_object() || j.value("key", std::string()) != key || !j.contains("response") ||
      !j["response"].is_string()) {
    throw InputError(path + ": corrupt response-cache entry (expected {\"key\": \"" + key +
                     "\", \"response\": string, ...}): delete it to refetch");
  }
  return j["response"].get<std::string>();
}

void ResponseCache::store(const Json& request, const std::string& response) const {
  const std::string k = key(request);
  const Json entry{{"key", k},
                   {"request", request},
                   {"response", response},
                   {"stored_at", utc_timestamp(std::chrono::system_clock::now())}};
  write_file_atomic(path_of(k), entry.dump(2, ' ', false, Json::error_handler_t::replace) + "\n");
}

}  // namespace mcv::synth

#include "synth/chat.h"

#include "core/error.h"
#include "core/hash.h"

namespace mcv::synth {

Json messages_to_json(const std::vector<Message>& messages) {
  Json out = Json::array();
  for (const Message& m : messages) out.push_back({{"role", m.role}, {"content", m.content}});
  return out;
}

std::vector<Message> messages_from_json(const Json& j, const std::string& where) {
  if (!j.is_array()) throw InputError(where + ": field \"messages\": expected a list of messages");
  std::vector<Message> out;
  out.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) {
    const Json& m = j[i];
    const std::string at = where + ": messages[" + std::to_string(i) + "]";
    if (!m.is_object()) throw InputError(at + ": expected an object with \"role\" and \"content\"");
    const auto role = m.find("role");
    const auto content = m.find("content");
    if (role == m.end() || !role->is_string()) throw InputError(at + ": expected a string field \"role\"");
    if (content == m.end() || !content->is_string()) {
      throw InputError(at + ": expected a string field \"content\"");
    }
    out.push_back({role->get<std::string>(), content->get<std::string>()});
  }
  return out;
}

std::string messages_hash(const std::vector<Message>& messages) {
  return sha256_hex(canonical_json(messages_to_json(messages)));
}

}  // namespace mcv::synth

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

ChatUsage& ChatUsage::operator+=(const ChatUsage& o) {
  prompt_tokens += o.prompt_tokens;
  completion_tokens += o.completion_tokens;
  reasoning_tokens += o.reasoning_tokens;
  reports += o.reports;
  reasoning_reports += o.reasoning_reports;
  seconds += o.seconds;
  return *this;
}

ChatUsage ChatUsage::operator-(const ChatUsage& o) const {
  ChatUsage d;
  d.prompt_tokens = prompt_tokens - o.prompt_tokens;
  d.completion_tokens = completion_tokens - o.completion_tokens;
  d.reasoning_tokens = reasoning_tokens - o.reasoning_tokens;
  d.reports = reports - o.reports;
  d.reasoning_reports = reasoning_reports - o.reasoning_reports;
  d.seconds = seconds - o.seconds;
  return d;
}

std::string messages_hash(const std::vector<Message>& messages) {
  return sha256_hex(canonical_json(messages_to_json(messages)));
}

}  // namespace mcv::synth

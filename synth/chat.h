#pragma once
// Chat sources: whatever answers a designer dialogue (an LLM endpoint, a recorded transcript, the builtin
// offline designer) behind one interface, so that extraction, reflection and reports never depend on which
// one produced an answer.

#include <string>
#include <vector>

#include "core/io.h"

namespace mcv::synth {

// One chat message. role is "system", "user" or "assistant" (OpenAI chat-completions roles).
struct Message {
  std::string role;
  std::string content;

  bool operator==(const Message& o) const { return role == o.role && content == o.content; }
  bool operator!=(const Message& o) const { return !(*this == o); }
};

// [{"role": ..., "content": ...}, ...] in order.
Json messages_to_json(const std::vector<Message>& messages);

// Inverse of messages_to_json. `where` names the source in messages ("transcript.jsonl: line 3"). Throws
// InputError unless `j` is a list of objects with string fields "role" and "content".
std::vector<Message> messages_from_json(const Json& j, const std::string& where);

// canonical_json (core/io.h) is the text every hash of a JSON value is taken of.

// SHA-256 (hex) of canonical_json(messages_to_json(messages)): identifies a conversation prefix.
std::string messages_hash(const std::vector<Message>& messages);

// Something that answers a conversation. Implementations: LlmClient (llm_client.h), ReplaySource (replay.h),
// and the builtin designer. A source may keep state between calls (a replay cursor, an exchange counter), so
// one source serves one conversation sequence on one thread.
class ChatSource {
 public:
  virtual ~ChatSource() = default;

  // The assistant's answer to `messages` (the whole conversation so far, last message usually "user").
  // Precondition: messages is non-empty. Throws ServiceError when the source cannot answer (network, HTTP,
  // malformed response, replay divergence) and InputError for malformed arguments.
  virtual std::string complete(const std::vector<Message>& messages) = 0;

  // Short designer kind for reports and transcripts: "llm", "replay", "builtin".
  virtual std::string name() const = 0;

  // Human-readable detail for reports: e.g. "llm: model gpt-4o at https://api.openai.com/v1".
  // Never contains credentials.
  virtual std::string describe() const { return name(); }
};

}  // namespace mcv::synth

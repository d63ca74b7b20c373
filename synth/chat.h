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

// What a source's answers cost so far, as its server reported it (zero for offline sources).
struct ChatUsage {
  long long prompt_tokens = 0, completion_tokens = 0, reasoning_tokens = 0;
  int reports = 0;            // answers that carried a usage object
  int reasoning_reports = 0;  // of which named their reasoning tokens
  double seconds = 0.0;       // wall time of the HTTP attempts

  ChatUsage& operator+=(const ChatUsage& o);
  ChatUsage operator-(const ChatUsage& o) const;
};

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

  // Tokens and time of every answer so far (sources without a server: zero).
  virtual ChatUsage usage() const { return {}; }

  // What the reports must say about how the answers were obtained (e.g. a parameter the server rejected, so the
  // run was not at the requested temperature); never credentials. Empty for most sources.
  virtual std::vector<std::string> service_notes() const { return {}; }
};

}  // namespace mcv::synth

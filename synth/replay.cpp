#include "synth/replay.h"

#include <algorithm>

#include <fmt/format.h>

#include "core/error.h"

namespace mcv::synth {

namespace {

constexpr std::size_t kExcerptBefore = 20;  // characters of context shown before a difference
constexpr std::size_t kExcerptAfter = 40;   // and from it on

std::string quoted_excerpt(const std::string& text, std::size_t offset) {
  if (offset >= text.size()) return "<end of text>";
  const std::size_t from = offset > kExcerptBefore ? offset - kExcerptBefore : 0;
  std::string s = text.substr(from, offset - from + kExcerptAfter);
  std::string out = from > 0 ? "\"..." : "\"";
  for (char c : s) {
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '"') {
      out += "\\\"";
    } else {
      out += c;
    }
  }
  out += from + s.size() < text.size() ? "...\"" : "\"";
  return out;
}

}  // namespace

std::string describe_difference(const std::vector<Message>& recorded, const std::vector<Message>& request) {
  const std::size_t n = std::min(recorded.size(), request.size());
  for (std::size_t i = 0; i < n; ++i) {
    const Message& a = recorded[i];
    const Message& b = request[i];
    if (a.role != b.role) {
      return fmt::format("message {} has role \"{}\" but the recording has \"{}\"", i, b.role, a.role);
    }
    if (a.content != b.content) {
      const auto diff = std::mismatch(a.content.begin(), a.content.end(), b.content.begin(), b.content.end());
      const std::size_t off = static_cast<std::size_t>(diff.first - a.content.begin());
      return fmt::format("message {} (role {}) differs at character {}: recorded {}, requested {}", i, a.role, off,
                         quoted_excerpt(a.content, off), quoted_excerpt(b.content, off));
    }
  }
  if (request.size() > recorded.size()) {
    return fmt::format("the request has {} messages, the recording {}; first extra: message {} (role {}): {}",
                       request.size(), recorded.size(), n, request[n].role, quoted_excerpt(request[n].content, 0));
  }
  if (recorded.size() > request.size()) {
    return fmt::format("the request has {} messages, the recording {}; missing: message {} (role {}): {}",
                       request.size(), recorded.size(), n, recorded[n].role, quoted_excerpt(recorded[n].content, 0));
  }
  return "";
}

ReplaySource::ReplaySource(const std::string& path) : path_(path) {
  bool complete = false;
  for (TranscriptEntry& e : read_transcript(path, &complete)) {
    if (e.ok) answers_.push_back(std::move(e));
  }
  if (answers_.empty()) throw InputError(path + ": transcript holds no answered exchange (no line with \"ok\": true)");
  if (!complete)
    throw InputError(path + ": incomplete transcript (no end record \"transcript_end\"): the run that wrote it was "
                     "interrupted or failed before it finished, so it does not hold the whole conversation; replay "
                     "needs the transcript of a finished run");
}

std::string ReplaySource::describe() const {
  const TranscriptEntry& first = answers_.front();
  return fmt::format("replay: {} ({} recorded answers, recorded from {}{})", path_, answers_.size(), first.source,
                     first.model.empty() ? "" : " model " + first.model);
}

std::string ReplaySource::complete(const std::vector<Message>& messages) {
  if (next_ >= answers_.size()) {
    throw ServiceError(fmt::format("replay {}: the conversation diverges at exchange {}: the transcript has only {} "
                                   "recorded answers",
                                   path_, next_ + 1, answers_.size()));
  }
  const TranscriptEntry& e = answers_[next_];
  if (messages_hash(messages) != e.messages_hash || messages != e.messages) {
    std::string why = describe_difference(e.messages, messages);
    if (why.empty()) why = "the messages match but the recorded messages_hash does not (edited transcript?)";
    throw ServiceError(fmt::format("replay {}: the conversation diverges at exchange {} (transcript exchange {}): {}",
                                   path_, next_ + 1, e.exchange, why));
  }
  ++next_;
  return e.response;
}

}  // namespace mcv::synth

#pragma once
// Replay: re-runs a JSONL transcript offline, deterministically. The n-th complete() call returns the n-th
// recorded answer (transcript entries with "ok": true, in file order: cache hits included, failed attempts
// skipped), after checking that the request's messages are exactly the recorded ones (by messages_hash, then
// message by message to explain a difference).

#include <cstddef>
#include <string>
#include <vector>

#include "synth/chat.h"
#include "synth/transcript.h"

namespace mcv::synth {

class ReplaySource : public ChatSource {
 public:
  // Reads `path` (read_transcript: InputError on malformed lines). Throws InputError when it holds no answer or
  // lacks the end record (the recording run was interrupted or failed: its conversation is not the whole one).
  explicit ReplaySource(const std::string& path);

  // The recorded answer of the next exchange. Throws ServiceError when the transcript is exhausted or when
  // `messages` differ from the recording: the message names the exchange (1-based, with its transcript
  // exchange number), the first differing message (index and role), the character offset of the first
  // difference and a short excerpt of both texts around it.
  std::string complete(const std::vector<Message>& messages) override;
  std::string name() const override { return "replay"; }
  std::string describe() const override;  // "replay: PATH (n recorded answers, recorded from <source> model M)"

  const std::string& path() const { return path_; }
  std::size_t consumed() const { return next_; }
  std::size_t size() const { return answers_.size(); }
  // True when every recorded answer was used.
  bool exhausted() const { return next_ == answers_.size(); }

 private:
  std::string path_;
  std::vector<TranscriptEntry> answers_;
  std::size_t next_ = 0;
};

// Why `request` differs from `recorded`, in words (first differing message, role, character offset and excerpts
// of both); empty when they are equal.
std::string describe_difference(const std::vector<Message>& recorded, const std::vector<Message>& request);

}  // namespace mcv::synth

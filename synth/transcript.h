#pragma once
// JSONL transcripts: one JSON object per line for every exchange with a chat source (and, for the LLM client,
// every HTTP attempt), appended and flushed line by line so that an interrupted run keeps everything up to the
// last complete line. A run that finishes ends the file with one end record, {"transcript_end": {"exchanges": N,
// "finished_at": "..."}}: a transcript without it is recognisably incomplete (its run was interrupted or failed),
// and replay refuses it. A synthesis also writes, after each answer the toolkit checked, one repair-round record
// {"repair_round": {"dialogue", "round", "findings_sent": [...], "steps_changed": [...],
// "changed_from_accepted": [...], "verdict"}} (reports::RepairRound): what the designer had been told before
// that answer, which steps its code changed (by comparing step texts, with the previous answer and with the last
// accepted design) and the verdict after it. Readers skip these records (replay answers from the exchanges
// alone), so transcripts with and without them replay alike. Transcripts never hold credentials: no API key, no Authorization header, and endpoints
// are written without user-info.

#include <chrono>
#include <cstddef>
#include <fstream>
#include <mutex>
#include <string>
#include <vector>

#include "core/io.h"
#include "synth/chat.h"

namespace mcv::synth {

// One line of a transcript.
struct TranscriptEntry {
  std::size_t exchange = 0;   // 1-based number of the complete() call within the transcript
  int attempt = 0;            // 1-based HTTP attempt; 0 for cache hits and sources without HTTP
  std::string source;         // ChatSource::name(): "llm", "replay", "builtin"
  std::string model;          // model name; empty when the source has none
  std::string endpoint;       // request URL without credentials; empty for offline sources
  std::vector<Message> messages;  // the request's conversation
  std::string messages_hash;  // messages_hash(messages): what replay checks
  std::string request_key;    // response-cache key of the request; empty when not applicable
  bool ok = false;            // true: `response` is the answer the conversation received
  bool cached = false;        // answered from the response cache (no HTTP request)
  std::string response;       // assistant text (empty unless ok, or the text of an answer cut off by the limit)
  int status = 0;             // HTTP status code; 0 when there was no HTTP response
  std::string error;          // why the attempt failed; empty when ok
  std::string finish_reason;  // choices[0].finish_reason when the server gave one ("stop", "length")
  double latency_ms = 0.0;    // wall time of the attempt
  std::string started_at;     // ISO 8601 UTC, millisecond resolution
  std::string finished_at;
  Json usage;                 // the server's "usage" object, or null
  std::string served_model;   // the "model" the server's answer names; empty when it named none
  Json parameters;            // the request's parameters apart from the messages (model, temperature, ...), or null
  std::string note;           // what the client changed for this attempt and why (a rejected parameter dropped)
};

Json transcript_entry_to_json(const TranscriptEntry& e);

// Throws InputError naming `where` and the field when a required field is missing or has the wrong type.
TranscriptEntry transcript_entry_from_json(const Json& j, const std::string& where);

// "2024-05-01T12:34:56.789Z".
std::string utc_timestamp(std::chrono::system_clock::time_point t);

// Appends entries to a JSONL file. Thread-safe (one mutex); each append writes one line and flushes it.
class TranscriptWriter {
 public:
  enum class Mode { kAppend, kTruncate };

  // Opens (creating) `path`. In kAppend mode exchange numbers continue after the largest one already in the
  // file. Throws InputError naming the path when it cannot be opened.
  explicit TranscriptWriter(const std::string& path, Mode mode = Mode::kAppend);

  // Reserves the next exchange number (1-based).
  std::size_t next_exchange();

  // Writes one line and flushes. Throws InputError naming the path when the write fails or after finish().
  void append(const TranscriptEntry& entry);

  // Writes one non-exchange record (a repair round: {"repair_round": {...}}) and flushes. Throws InputError as
  // append does.
  void append_record(const Json& record);

  // Writes the end record and closes the file: the transcript is complete. Call once, when the run that records
  // has finished (never on an error or interruption path). Throws InputError naming the path when the write fails.
  void finish();

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::ofstream out_;
  std::mutex mutex_;
  std::size_t last_exchange_ = 0;
  bool finished_ = false;
};

// The key of a repair-round record.
inline constexpr const char* kRepairRoundRecord = "repair_round";

// Every entry of a transcript, in file order. Blank lines are skipped, repair-round records too (returned in
// `rounds` when it is not null, each the record's inner object). Throws InputError
// "<path>: line N: ..." on malformed lines and on any line after the end record. `complete` (nullable): whether
// the file ends with the end record.
std::vector<TranscriptEntry> read_transcript(const std::string& path, bool* complete = nullptr,
                                            std::vector<Json>* rounds = nullptr);

// A ChatSource that forwards to `inner` and writes one transcript line per complete() call (ok with the answer,
// or the error text before rethrowing). For sources that do not write transcripts themselves (the builtin
// designer); LlmClient writes its own, per HTTP attempt. Both referents must outlive this object.
class RecordingSource : public ChatSource {
 public:
  RecordingSource(ChatSource& inner, TranscriptWriter& writer) : inner_(inner), writer_(writer) {}
  std::string complete(const std::vector<Message>& messages) override;
  std::string name() const override { return inner_.name(); }
  std::string describe() const override { return inner_.describe(); }
  ChatUsage usage() const override { return inner_.usage(); }
  std::vector<std::string> service_notes() const override { return inner_.service_notes(); }

 private:
  ChatSource& inner_;
  TranscriptWriter& writer_;
};

}  // namespace mcv::synth

#include "synth/transcript.h"

#include <ctime>
#include <filesystem>

#include <fmt/format.h>

#include "core/error.h"

namespace mcv::synth {

namespace {
// The key of the end record that completes a transcript.
constexpr const char* kEndRecord = "transcript_end";
}  // namespace

Json transcript_entry_to_json(const TranscriptEntry& e) {
  return Json{{"exchange", e.exchange},
              {"attempt", e.attempt},
              {"source", e.source},
              {"model", e.model},
              {"endpoint", e.endpoint},
              {"messages", messages_to_json(e.messages)},
              {"messages_hash", e.messages_hash},
              {"request_key", e.request_key},
              {"ok", e.ok},
              {"cached", e.cached},
              {"response", e.response},
              {"status", e.status},
              {"error", e.error},
              {"finish_reason", e.finish_reason},
              {"latency_ms", e.latency_ms},
              {"started_at", e.started_at},
              {"finished_at", e.finished_at},
              {"usage", e.usage},
              {"served_model", e.served_model},
              {"parameters", e.parameters},
              {"note", e.note}};
}

namespace {

template <typename T>
T field(const Json& j, const char* name, const std::string& where, const char* expected) {
  const auto it = j.find(name);
  if (it == j.end()) throw InputError(where + ": missing field \"" + name + "\"");
  try {
    return it->get<T>();
  } catch (const Json::exception&) {
    throw InputError(where + ": field \"" + name + "\": expected " + expected + ", found " + it->dump());
  }
}

}  // namespace

TranscriptEntry transcript_entry_from_json(const Json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where + ": expected a JSON object per line");
  TranscriptEntry e;
  e.exchange = field<std::size_t>(j, "exchange", where, "a non-negative integer");
  e.attempt = field<int>(j, "attempt", where, "an integer");
  e.source = field<std::string>(j, "source", where, "a string");
  e.model = field<std::string>(j, "model", where, "a string");
  e.endpoint = field<std::string>(j, "endpoint", where, "a string");
  const auto msgs = j.find("messages");
  if (msgs == j.end()) throw InputError(where + ": missing field \"messages\"");
  e.messages = messages_from_json(*msgs, where);
  e.messages_hash = field<std::string>(j, "messages_hash", where, "a string");
  e.request_key = field<std::string>(j, "request_key", where, "a string");
  e.ok = field<bool>(j, "ok", where, "true or false");
  e.cached = field<bool>(j, "cached", where, "true or false");
  e.response = field<std::string>(j, "response", where, "a string");
  e.status = field<int>(j, "status", where, "an integer");
  e.error = field<std::string>(j, "error", where, "a string");
  e.finish_reason = field<std::string>(j, "finish_reason", where, "a string");
  e.latency_ms = field<double>(j, "latency_ms", where, "a number");
  e.started_at = field<std::string>(j, "started_at", where, "a string");
  e.finished_at = field<std::string>(j, "finished_at", where, "a string");
  e.usage = j.value("usage", Json());
  // Optional: transcripts written before these fields existed stay readable.
  if (j.contains("served_model")) e.served_model = field<std::string>(j, "served_model", where, "a string");
  e.parameters = j.value("parameters", Json());
  if (j.contains("note")) e.note = field<std::string>(j, "note", where, "a string");
  return e;
}

std::string utc_timestamp(std::chrono::system_clock::time_point t) {
  using namespace std::chrono;
  const auto ms = duration_cast<milliseconds>(t.time_since_epoch()).count();
  std::time_t secs = static_cast<std::time_t>(ms / 1000);
  long frac = static_cast<long>(ms % 1000);
  if (frac < 0) {
    frac += 1000;
    --secs;
  }
  std::tm tm{};
  gmtime_r(&secs, &tm);
  return fmt::format("{:04d}-{:02d}-{:02d}T{:02d}:{:02d}:{:02d}.{:03d}Z", tm.tm_year + 1900, tm.tm_mon + 1,
                     tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, frac);
}

TranscriptWriter::TranscriptWriter(const std::string& path, Mode mode) : path_(path) {
  if (mode == Mode::kAppend && std::filesystem::exists(path)) {
    // Continue numbering; lines that do not parse are someone else's problem (read_transcript reports them).
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
      const Json j = Json::parse(line, nullptr, false);
      if (j.is_object() && j.contains(kEndRecord))
        throw InputError(path + ": the transcript is complete (it ends with its end record); record into a new file");
      if (j.is_object() && j.contains("exchange") && j["exchange"].is_number_unsigned()) {
        last_exchange_ = std::max(last_exchange_, j["exchange"].get<std::size_t>());
      }
    }
  }
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) make_directories(parent.string());
  out_.open(path, mode == Mode::kAppend ? std::ios::app : std::ios::trunc);
  if (!out_) throw InputError(path + ": cannot open transcript for writing");
}

std::size_t TranscriptWriter::next_exchange() {
  std::lock_guard<std::mutex> lock(mutex_);
  return ++last_exchange_;
}

void TranscriptWriter::append(const TranscriptEntry& entry) {
  const std::string line = canonical_json(transcript_entry_to_json(entry));
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) throw InputError(path_ + ": transcript already finished (no entry may follow its end record)");
  out_ << line << '\n';
  out_.flush();
  if (!out_) throw InputError(path_ + ": write to transcript failed");
}

void TranscriptWriter::append_record(const Json& record) {
  const std::string line = canonical_json(record);
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) throw InputError(path_ + ": transcript already finished (no record may follow its end record)");
  out_ << line << '\n';
  out_.flush();
  if (!out_) throw InputError(path_ + ": write to transcript failed");
}

void TranscriptWriter::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  const Json end{{kEndRecord,
                  {{"exchanges", last_exchange_}, {"finished_at", utc_timestamp(std::chrono::system_clock::now())}}}};
  out_ << canonical_json(end) << '\n';
  out_.close();
  if (!out_) throw InputError(path_ + ": write to transcript failed");
  finished_ = true;
}

std::vector<TranscriptEntry> read_transcript(const std::string& path, bool* complete, std::vector<Json>* rounds) {
  const std::string text = read_text_file(path);
  std::vector<TranscriptEntry> out;
  std::size_t start = 0, line_no = 0, end_line = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    ++line_no;
    const std::string line = text.substr(start, end - start);
    start = end + 1;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = path + ": line " + std::to_string(line_no);
    Json j;
    try {
      j = Json::parse(line);
    } catch (const Json::parse_error& e) {
      throw InputError(where + ": malformed JSON (" + std::string(e.what()) + ")");
    }
    if (end_line != 0)
      throw InputError(where + ": a record after the end record of line " + std::to_string(end_line) +
                       " (two transcripts in one file?)");
    if (j.is_object() && j.contains(kEndRecord)) {
      end_line = line_no;
      continue;
    }
    if (j.is_object() && j.size() == 1 && j.contains(kRepairRoundRecord)) {
      if (!j[kRepairRoundRecord].is_object())
        throw InputError(where + ": \"" + kRepairRoundRecord + "\" must be an object");
      if (rounds) rounds->push_back(j[kRepairRoundRecord]);
      continue;
    }
    out.push_back(transcript_entry_from_json(j, where));
  }
  if (complete) *complete = end_line != 0;
  return out;
}

std::string RecordingSource::complete(const std::vector<Message>& messages) {
  TranscriptEntry e;
  e.exchange = writer_.next_exchange();
  e.source = inner_.name();
  e.messages = messages;
  e.messages_hash = messages_hash(messages);
  const auto wall0 = std::chrono::system_clock::now();
  const auto t0 = std::chrono::steady_clock::now();
  e.started_at = utc_timestamp(wall0);
  auto finish = [&] {
    e.latency_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    e.finished_at = utc_timestamp(std::chrono::system_clock::now());
    writer_.append(e);
  };
  try {
    e.response = inner_.complete(messages);
  } catch (const std::exception& ex) {
    e.error = ex.what();
    finish();
    throw;
  }
  e.ok = true;
  finish();
  return e.response;
}

}  // namespace mcv::synth

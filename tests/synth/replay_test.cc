#include "synth/replay.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "synth/llm_client.h"
#include "test_servers.h"
#include "test_util.h"

namespace mcv::synth {
namespace {

using namespace std::chrono_literals;
using testing::completion_body;
using testing::expect_throw_containing;
using testing::Reply;
using testing::ScriptedServer;
using testing::TempDir;

const std::vector<Message> kFirst = {{"system", "You design controllers."}, {"user", "Strategy: balance the pole."}};

std::vector<Message> second_turn() {
  std::vector<Message> m = kFirst;
  m.push_back({"assistant", "answer one"});
  m.push_back({"user", "Reflection: line 3, column 7: unknown name `Ax`; expected one of A, B."});
  return m;
}

// Records a two-exchange conversation (with one failed attempt in between) through the real client; `finish`:
// end the transcript with its end record, as a run that finished does.
void record(const std::string& path, bool finish = true) {
  ScriptedServer server({{200, completion_body("answer one"), {}, 0ms},
                         {500, "oops", {}, 0ms},
                         {200, completion_body("answer two"), {}, 0ms}});
  TranscriptWriter transcript(path);
  LlmConfig cfg;
  cfg.base_url = server.base_url();
  cfg.model = "recorded-model";
  cfg.initial_backoff = 1ms;
  LlmClient client(cfg, &transcript);
  ASSERT_EQ(client.complete(kFirst), "answer one");
  ASSERT_EQ(client.complete(second_turn()), "answer two");
  if (finish) transcript.finish();
}

TEST(Replay, ReproducesRecordedAnswersInOrder) {
  TempDir dir;
  record(dir.file("t.jsonl"));
  ASSERT_EQ(read_transcript(dir.file("t.jsonl")).size(), 3u);  // the 500 attempt is recorded too
  for (int run = 0; run < 2; ++run) {  // deterministic: every replay gives the same answers
    ReplaySource replay(dir.file("t.jsonl"));
    EXPECT_EQ(replay.size(), 2u);
    EXPECT_EQ(replay.complete(kFirst), "answer one");
    EXPECT_EQ(replay.complete(second_turn()), "answer two");
    EXPECT_TRUE(replay.exhausted());
    EXPECT_NE(replay.describe().find("recorded from llm model recorded-model"), std::string::npos);
  }
}

TEST(Replay, DetectsChangedMessageWithOffsetAndExcerpts) {
  TempDir dir;
  record(dir.file("t.jsonl"));
  ReplaySource replay(dir.file("t.jsonl"));
  replay.complete(kFirst);
  std::vector<Message> changed = second_turn();
  changed[3].content = "Reflection: line 3, column 9: unknown name `Ax`; expected one of A, B.";
  // "Reflection: line 3, column " is 27 characters; the difference is at offset 27.
  const std::string msg = expect_throw_containing<ServiceError>(
      [&] { replay.complete(changed); },
      {"diverges at exchange 2", "transcript exchange 2", "message 3 (role user) differs at character 27",
       "recorded \"...ion: line 3, column 7: unknown", "requested \"...ion: line 3, column 9: unknown"});
  EXPECT_EQ(replay.consumed(), 1u);
}

TEST(Replay, DetectsExtraAndMissingMessagesAndRoles) {
  TempDir dir;
  record(dir.file("t.jsonl"));
  {
    ReplaySource replay(dir.file("t.jsonl"));
    std::vector<Message> longer = kFirst;
    longer.push_back({"user", "one more thing"});
    expect_throw_containing<ServiceError>([&] { replay.complete(longer); },
                                          {"exchange 1", "the request has 3 messages, the recording 2",
                                           "first extra: message 2 (role user): \"one more thing\""});
  }
  {
    ReplaySource replay(dir.file("t.jsonl"));
    expect_throw_containing<ServiceError>([&] { replay.complete({kFirst[0]}); },
                                          {"the request has 1 messages, the recording 2", "missing: message 1"});
  }
  {
    ReplaySource replay(dir.file("t.jsonl"));
    std::vector<Message> swapped = kFirst;
    swapped[1].role = "assistant";
    expect_throw_containing<ServiceError>([&] { replay.complete(swapped); },
                                          {"message 1 has role \"assistant\" but the recording has \"user\""});
  }
}

TEST(Replay, ExhaustedTranscriptIsADivergence) {
  TempDir dir;
  record(dir.file("t.jsonl"));
  ReplaySource replay(dir.file("t.jsonl"));
  replay.complete(kFirst);
  replay.complete(second_turn());
  expect_throw_containing<ServiceError>([&] { replay.complete(second_turn()); },
                                        {"diverges at exchange 3", "only 2 recorded answers"});
}

TEST(Replay, RecordingSourceRoundTrips) {
  // Replaying through RecordingSource writes a transcript that replays identically.
  TempDir dir;
  record(dir.file("a.jsonl"));
  {
    ReplaySource replay(dir.file("a.jsonl"));
    TranscriptWriter writer(dir.file("b.jsonl"), TranscriptWriter::Mode::kTruncate);
    RecordingSource recorder(replay, writer);
    EXPECT_EQ(recorder.name(), "replay");
    recorder.complete(kFirst);
    recorder.complete(second_turn());
    expect_throw_containing<ServiceError>([&] { recorder.complete(kFirst); }, {"diverges at exchange 3"});
    writer.finish();
  }
  const auto b = read_transcript(dir.file("b.jsonl"));
  ASSERT_EQ(b.size(), 3u);
  EXPECT_FALSE(b[2].ok);
  EXPECT_NE(b[2].error.find("diverges"), std::string::npos);
  ReplaySource again(dir.file("b.jsonl"));
  EXPECT_EQ(again.complete(kFirst), "answer one");
  EXPECT_EQ(again.complete(second_turn()), "answer two");
}

TEST(Replay, MalformedTranscriptsNameTheLine) {
  TempDir dir;
  write_file_atomic(dir.file("bad.jsonl"), "\n{\"exchange\": 1}\n");
  expect_throw_containing<InputError>([&] { ReplaySource r(dir.file("bad.jsonl")); },
                                      {"bad.jsonl: line 2", "missing field \"attempt\""});
  write_file_atomic(dir.file("broken.jsonl"), "{not json\n");
  expect_throw_containing<InputError>([&] { ReplaySource r(dir.file("broken.jsonl")); },
                                      {"broken.jsonl: line 1", "malformed JSON"});
  write_file_atomic(dir.file("empty.jsonl"), "");
  expect_throw_containing<InputError>([&] { ReplaySource r(dir.file("empty.jsonl")); }, {"no answered exchange"});
}

TEST(Transcript, AppendContinuesExchangeNumbers) {
  TempDir dir;
  record(dir.file("t.jsonl"), /*finish=*/false);
  TranscriptWriter writer(dir.file("t.jsonl"));
  EXPECT_EQ(writer.next_exchange(), 3u);
}

TEST(Transcript, EndRecordMarksCompletion) {
  TempDir dir;
  record(dir.file("done.jsonl"));
  bool complete = false;
  EXPECT_EQ(read_transcript(dir.file("done.jsonl"), &complete).size(), 3u);  // the end record is no entry
  EXPECT_TRUE(complete);
  // A finished transcript takes no more entries, in this process or by appending to the file.
  expect_throw_containing<InputError>([&] { TranscriptWriter w(dir.file("done.jsonl")); },
                                      {"done.jsonl", "transcript is complete"});
  // A record after the end record (two runs in one file) is refused with its line.
  const std::string text = read_text_file(dir.file("done.jsonl"));
  const std::string first_line = text.substr(0, text.find('\n') + 1);
  write_file_atomic(dir.file("two.jsonl"), text + first_line);
  expect_throw_containing<InputError>([&] { read_transcript(dir.file("two.jsonl")); },
                                      {"two.jsonl: line 5", "after the end record of line 4"});
}

TEST(Transcript, RepairRoundRecordsAreReadApartAndReplayIgnoresThem) {
  TempDir dir;
  record(dir.file("plain.jsonl"), /*finish=*/false);
  const std::string plain = read_text_file(dir.file("plain.jsonl"));
  const std::size_t cut = plain.find('\n') + 1;  // after the first exchange's line
  const Json round{{kRepairRoundRecord,
                    {{"dialogue", "data_flow"},
                     {"round", 1},
                     {"findings_sent", Json::array()},
                     {"steps_changed", {"tracking_converter"}},
                     {"changed_from_accepted", {"tracking_converter"}},
                     {"verdict", "rejected: line 3, column 7: unknown name `Ax`"}}}};
  write_file_atomic(dir.file("rounds.jsonl"), plain.substr(0, cut) + round.dump() + "\n" + plain.substr(cut));
  {
    TranscriptWriter w(dir.file("rounds.jsonl"));  // appending continues after the records too
    EXPECT_EQ(w.next_exchange(), 3u);
    w.append_record(round);
    w.finish();
  }
  {
    TranscriptWriter w(dir.file("plain.jsonl"));
    w.finish();
  }
  // With and without the records: the same exchanges, and replay gives the same answers.
  for (const char* name : {"plain.jsonl", "rounds.jsonl"}) {
    std::vector<Json> rounds;
    bool complete = false;
    EXPECT_EQ(read_transcript(dir.file(name), &complete, &rounds).size(), 3u) << name;
    EXPECT_TRUE(complete);
    EXPECT_EQ(rounds.size(), std::string(name) == "plain.jsonl" ? 0u : 2u);
    ReplaySource replay(dir.file(name));
    EXPECT_EQ(replay.complete(kFirst), "answer one");
    EXPECT_EQ(replay.complete(second_turn()), "answer two");
    EXPECT_TRUE(replay.exhausted());
  }
  std::vector<Json> rounds;
  read_transcript(dir.file("rounds.jsonl"), nullptr, &rounds);
  EXPECT_EQ(rounds.at(0).at("steps_changed"), Json({"tracking_converter"}));
  // A repair-round record that is not an object is refused with its line.
  write_file_atomic(dir.file("bad.jsonl"), plain.substr(0, cut) + "{\"repair_round\": 3}\n");
  expect_throw_containing<InputError>([&] { read_transcript(dir.file("bad.jsonl")); },
                                      {"bad.jsonl: line 2", "\"repair_round\" must be an object"});
}

TEST(Replay, RefusesAnIncompleteTranscript) {
  TempDir dir;
  // A run that stopped after its exchanges without finishing (interrupted, crashed): no end record.
  record(dir.file("cut.jsonl"), /*finish=*/false);
  bool complete = true;
  EXPECT_EQ(read_transcript(dir.file("cut.jsonl"), &complete).size(), 3u);
  EXPECT_FALSE(complete);
  expect_throw_containing<InputError>([&] { ReplaySource r(dir.file("cut.jsonl")); },
                                      {"cut.jsonl: incomplete transcript", "interrupted or failed"});
  // The same with a finished transcript cut after its first line.
  record(dir.file("whole.jsonl"));
  const std::string text = read_text_file(dir.file("whole.jsonl"));
  write_file_atomic(dir.file("head.jsonl"), text.substr(0, text.find('\n') + 1));
  expect_throw_containing<InputError>([&] { ReplaySource r(dir.file("head.jsonl")); }, {"incomplete transcript"});
}

}  // namespace
}  // namespace mcv::synth

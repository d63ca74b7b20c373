#pragma once
// The results of a benchmark in its --out folder, resumable and the same however the trials were scheduled:
//   results.part-<rank>.jsonl  one line per completed trial, appended (and flushed) as each trial ends by the
//                              process (MPI rank) that ran it; a torn line (the process was killed while
//                              writing it; the next run starts on a new line) is ignored on reading;
//   results.jsonl              at the end of a run, every record of results.jsonl and the part files, one per
//                              trial, in plan order, written atomically; then the part files are removed.
// A re-run reads both and skips the trials that have a record (records of trials that ended with a designer or
// service failure are run again).

#include <fstream>
#include <mutex>
#include <string>
#include <vector>

#include "benchmarks/harness/trial.h"

namespace mcv::bench {

// Every record in `out` (results.jsonl, then the part files in rank order), at most one per trial: the first,
// unless it records a designer/service failure and a later one does not (the trial was run again on resume).
// Throws InputError naming the file and line for a malformed line of results.jsonl or a malformed record.
std::vector<TrialRecord> read_records(const std::string& out);

// Appends records to results.part-<rank>.jsonl (thread-safe; each line flushed as it is written).
class PartWriter {
 public:
  PartWriter(const std::string& out, int rank);
  void append(const TrialRecord& record);

 private:
  std::string path_;
  std::ofstream file_;
  std::mutex mutex_;
};

// Writes `records` (already in their final order) as results.jsonl atomically and removes the part files.
void write_results(const std::string& out, const std::vector<TrialRecord>& records);

}  // namespace mcv::bench

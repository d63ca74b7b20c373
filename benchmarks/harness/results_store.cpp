#include "benchmarks/harness/results_store.h"

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "core/error.h"
#include "core/io.h"

namespace mcv::bench {
namespace {

namespace fs = std::filesystem;

// The part files in `out`, by rank.
std::vector<fs::path> part_files(const std::string& out) {
  std::vector<std::pair<int, fs::path>> parts;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(out, ec)) {
    const std::string name = e.path().filename().string();
    const std::string prefix = "results.part-", suffix = ".jsonl";
    if (name.rfind(prefix, 0) != 0 || name.size() <= prefix.size() + suffix.size()) continue;
    if (name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) continue;
    const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    if (digits.empty() || !std::all_of(digits.begin(), digits.end(), ::isdigit)) continue;
    parts.emplace_back(std::stoi(digits), e.path());
  }
  std::sort(parts.begin(), parts.end());
  std::vector<fs::path> paths;
  for (auto& p : parts) paths.push_back(p.second);
  return paths;
}

void read_file(const fs::path& path, bool may_be_torn, std::vector<TrialRecord>& records) {
  std::istringstream in(read_text_file(path.string()));
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) lines.push_back(line);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string where = path.string() + ": line " + std::to_string(i + 1);
    Json j;
    try {
      j = Json::parse(lines[i]);
    } catch (const Json::exception&) {
      if (may_be_torn) continue;  // a line a killed writer left unfinished (later runs start on a new line)
      throw InputError(where + ": not a JSON record (the file is not a benchmark's results)");
    }
    TrialRecord r = TrialRecord::from_json(j, where);
    const auto seen = std::find_if(records.begin(), records.end(), [&](const TrialRecord& x) { return x.key == r.key; });
    if (seen == records.end()) records.push_back(std::move(r));
    else if (!seen->error.empty() && r.error.empty()) *seen = std::move(r);  // the re-run of a failed trial
  }
}

}  // namespace

std::vector<TrialRecord> read_records(const std::string& out) {
  std::vector<TrialRecord> records;
  const fs::path results = fs::path(out) / "results.jsonl";
  if (fs::exists(results)) read_file(results, false, records);
  for (const fs::path& p : part_files(out)) read_file(p, true, records);
  return records;
}

PartWriter::PartWriter(const std::string& out, int rank)
    : path_((fs::path(out) / ("results.part-" + std::to_string(rank) + ".jsonl")).string()) {
  // A torn last line of an earlier, killed run would glue onto the next record: start on a fresh line.
  const bool needs_newline = fs::exists(path_) && fs::file_size(path_) > 0 && [&] {
    std::ifstream in(path_, std::ios::binary);
    in.seekg(-1, std::ios::end);
    return in.get() != '\n';
  }();
  file_.open(path_, std::ios::app);
  if (!file_) throw InputError(path_ + ": cannot open for appending");
  if (needs_newline) file_ << "\n" << std::flush;
}

void PartWriter::append(const TrialRecord& record) {
  std::lock_guard<std::mutex> lock(mutex_);
  file_ << record.to_json().dump() << "\n" << std::flush;
  if (!file_) throw InputError(path_ + ": cannot write a trial's record");
}

void write_results(const std::string& out, const std::vector<TrialRecord>& records) {
  std::string text;
  for (const TrialRecord& r : records) text += r.to_json().dump() + "\n";
  write_file_atomic((fs::path(out) / "results.jsonl").string(), text);
  for (const fs::path& p : part_files(out)) fs::remove(p);
}

}  // namespace mcv::bench

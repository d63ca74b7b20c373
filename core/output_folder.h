#pragma once
// A command's output folder (--out) that holds either the complete previous outputs or the complete new ones,
// never a mix: every file of a run is written into a hidden staging folder inside it (same file system, so the
// final moves are renames), and commit() moves the new set into place and removes the previous run's files that
// the new set does not contain, with SIGINT and SIGTERM blocked for those few renames. A run that ends without
// commit() (an error, an interruption: core/interrupt.h) removes its staging folder and leaves the folder as it
// was (and removes the folder itself when the run created it and it is still empty). Only a SIGKILL or a crash
// can leave a staging folder behind (".mcverify-staging-<pid>"), never a half-written output file.

#include <string>
#include <vector>

namespace mcv {

class OutputFolder {
 public:
  // Creates `dir` (and its parents) when missing and the staging folder inside it. `outputs`: every file name
  // the command may write there (a previous run's file of that name that commit() does not get is removed).
  // Throws InputError naming the folder when it cannot be created.
  OutputFolder(std::string dir, std::vector<std::string> outputs);
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  // Where to write the output file `name` (one of `outputs`) during the run: inside the staging folder.
  std::string staged(const std::string& name) const;
  const std::string& staging_dir() const { return staging_; }
  const std::string& dir() const { return dir_; }

  // Moves the staged files `written` (a subset of `outputs`, each written to staged(name)) into the folder and
  // removes the previous run's outputs not among them, then the staging folder. Throws InputError naming the
  // file when a move fails.
  void commit(const std::vector<std::string>& written);

 private:
  std::string dir_, staging_;
  std::vector<std::string> outputs_;
  bool created_dir_ = false, committed_ = false;
};

}  // namespace mcv

#pragma once
// A design as text: one block of the design language per step (ARCHITECTURE.md "The data, end to end").
//
// Steps, in canonical order:
//   task_model, tracking_model, task_controller, tracking_controller   (strategy dialogue)
//   task_converter, tracking_converter                                 (data-flow dialogue)
//   metrics                                                            (parameter dialogue; not part of the
//                                                                       control system)
// The design is always executable: it starts as Design::blank() (zero joint torques, no task controller) and each
// accepted block replaces its step. In converter steps (and metrics) a fix replaces only the functions it
// defines (replace_functions). canonical_text() is the text the certificate hashes.

#include <map>
#include <string>
#include <vector>

namespace mcv::synth {

class Design {
 public:
  // The step names in canonical order.
  static const std::vector<std::string>& step_names();
  // True for task_converter, tracking_converter and metrics: blocks made of defs, fixed function by function.
  static bool is_function_step(const std::string& step);

  // The blank design: setup_placeholder_model(), setup_arm_model(arm_type), no task controller
  // (task_controller = None), IdentityController on the arm, and a tracking converter returning zero torques.
  // `arm_type` is a name the compiler defines (CompileContext::robot).
  static Design blank();

  // The block of `step` ("" when the step holds no text). Throws InputError for an unknown step.
  const std::string& text(const std::string& step) const;
  const std::map<std::string, std::string>& steps() const { return steps_; }

  // Replaces the whole block of `step`. Throws InputError naming the valid steps for an unknown step.
  void replace_step(const std::string& step, const std::string& text);

  // Merges `text` into the block of a function step: each top-level def of `text` replaces the def of the same
  // name in the current block, in place (with the comment lines directly above it); defs not yet present are
  // appended; top-level lines of `text` outside defs (imports, comments) are added once, before the defs. Defs
  // of the current block that `text` does not name are kept unchanged. Throws InputError for a step that is not
  // a function step, and LangError (step, line, column) when `text` does not parse.
  void replace_functions(const std::string& step, const std::string& text);

  // Every step in canonical order, each under a header line "# --- step: NAME ---" and ending with one newline;
  // trailing whitespace on lines and blank lines at the ends of blocks are dropped, so equal designs have equal
  // text whatever the order of edits.
  std::string canonical_text() const;

  // The inverse of canonical_text(): a design file (design.py as `mcverify synthesize` writes it). Every step must
  // appear once, in canonical order, under its header line. Throws InputError naming `where` and the line for a
  // missing, repeated, unknown or misplaced header, or text before the first header.
  static Design from_canonical_text(const std::string& text, const std::string& where);

 private:
  std::map<std::string, std::string> steps_;  // every step name present (possibly "")
};

}  // namespace mcv::synth

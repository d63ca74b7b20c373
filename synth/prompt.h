#pragma once
// Prompt texts (prompts/*.md) with {{placeholders}} filled at run time. The texts are data, not code: they
// live under the prompts folder and are read when a dialogue starts.
//
// Placeholder syntax: "{{name}}" (spaces inside the braces allowed), name a lower-case identifier. Rendering
// is strict: every placeholder in the text needs a value and every value given must be used, so that a text
// and the code filling it cannot drift apart unnoticed. Substituted values are not scanned again.

#include <map>
#include <string>
#include <vector>

namespace mcv::synth {

// $MCVERIFY_DATA_DIR/prompts when that variable is set and non-empty, else the source tree's prompts folder
// (compile definition MCVERIFY_PROMPTS_DIR).
std::string default_prompts_dir();

struct PromptText {
  std::string path;  // where it was read from (named in every error)
  std::string text;

  // Placeholder names in order of first appearance. Throws InputError naming path and line on a malformed
  // placeholder ("{{task description}}", an unclosed "{{").
  std::vector<std::string> placeholders() const;
};

// Reads dir/<name>.md. Throws InputError naming the path when it cannot be read, and when `name` is not a
// lower-case identifier.
PromptText load_prompt(const std::string& name, const std::string& dir = default_prompts_dir());

// The text with every placeholder replaced by its value. Throws InputError naming the file, the line and the
// placeholder when a placeholder has no value, and naming the file and the value when a value is not used.
std::string render_prompt(const PromptText& prompt, const std::map<std::string, std::string>& values);

}  // namespace mcv::synth

#pragma once
// Block extraction from a designer's answer. The answer format is, per step,
//     <step_name>
//     ```python
//     ...code...
//     ```
// with any prose around the blocks. Extraction tolerates the slips LLMs make and reports each as a note:
//   - fences ``` or ~~~ (3 or more), with or without a language tag, indented (inside a list) or not;
//   - the tag spelt with other case, spaces, hyphens or underscores (<Task_Model>, < task model >, <taskmodel>),
//     decorated (**<task_model>**, `<task_model>`, ### <task_model>) or written as a heading without angle
//     brackets (### Task model, **task_model:**, `task_model:`, Step 1: task_model);
//   - prose between the tag and its block; the tag written inside the block as its first line;
//   - XML style <task_model> code </task_model> without a fence;
//   - a block repeated (the last one wins; a block under a tag on its own line wins over one under a tag
//     merely mentioned inside a sentence);
//   - a missing closing fence at the end of the answer;
//   - a single untagged block when exactly one step is expected.
// Anything else is a problem with a precise complaint meant to go back to the designer verbatim, e.g.
//   no block for step "task_model": found tags <task_modle> (did you mean task_model?)
//   step "x" has a tag but no fenced block after it (line 12)
//   unexpected step <foo> (line 7): this answer should contain only <a>, <b>

#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace mcv::synth {

struct ExtractedBlock {
  std::string step;           // the expected step name it was matched to
  std::string code;           // block text without fences, fence indentation removed, trailing blank lines dropped
  std::string language;       // the fence's info string, lower case ("python", "" when none)
  std::size_t tag_line = 0;   // 1-based line of the tag in the answer
  std::size_t code_line = 0;  // 1-based line of the block's first code line (for error positions)
};

struct Extraction {
  std::map<std::string, ExtractedBlock> blocks;  // step -> block
  std::vector<std::string> notes;                // slips that were accepted
  std::vector<std::string> problems;             // what the designer must fix; empty when ok()

  bool ok() const { return problems.empty(); }
  // The problems, one per line (for the reflection turn); empty when ok().
  std::string complaint() const;
};

// Extracts the blocks of `steps` (the step names this answer may contain; non-empty, each a lower-case
// identifier) from `answer`. With require_all every step needs a block (first turn of a dialogue); without it
// (reflection turns) at least one is needed. Never throws on any answer text; throws InputError when `steps`
// is empty or holds an invalid name.
Extraction extract_blocks(const std::string& answer, const std::vector<std::string>& steps, bool require_all = true);

// Normal form of a tag name: lower case, runs of spaces, hyphens and underscores as one '_', trimmed.
std::string normalize_step_name(const std::string& name);

}  // namespace mcv::synth

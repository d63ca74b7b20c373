#include "synth/extract.h"

#include <algorithm>
#include <cctype>
#include <optional>
#include <set>

#include <fmt/format.h>

#include "core/error.h"
#include "core/suggest.h"

namespace mcv::synth {

namespace {

bool is_blank(const std::string& s) { return s.find_first_not_of(" \t\r\n") == std::string::npos; }

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::string compact(const std::string& normalized) {
  std::string out;
  for (char c : normalized) {
    if (c != '_') out += c;
  }
  return out;
}

// The scanners below read tags and decorations character by character (std::regex once did it: libstdc++'s
// executor allocates per start position, ~10 us per byte under the sanitizers). Whitespace is ECMAScript's \s.
bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\v' || c == '\f' || c == '\r'; }
bool is_letter(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }
bool is_digit(char c) { return c >= '0' && c <= '9'; }
// A character of a tag's name after its first letter: letters, digits, '_', ' ', '-'.
bool is_name_char(char c) { return is_letter(c) || is_digit(c) || c == '_' || c == ' ' || c == '-'; }

std::size_t skip_spaces(const std::string& s, std::size_t i) {
  while (i < s.size() && is_space(s[i])) ++i;
  return i;
}

// A lower-case identifier: [a-z][a-z0-9_]*.
bool is_step_name(const std::string& s) {
  if (s.empty() || !(s[0] >= 'a' && s[0] <= 'z')) return false;
  return std::all_of(s.begin(), s.end(), [](char c) { return (c >= 'a' && c <= 'z') || is_digit(c) || c == '_'; });
}

// The length of the lead of a heading-like line: spaces, #'s and spaces, then a list marker ("- ", "* ", "+ ",
// "3. ", "3) ") with its spaces.
std::size_t lead_length(const std::string& s) {
  std::size_t i = skip_spaces(s, 0);
  if (i < s.size() && s[i] == '#') {
    while (i < s.size() && s[i] == '#') ++i;
    i = skip_spaces(s, i);
  }
  std::size_t j = i;
  if (j < s.size() && (s[j] == '-' || s[j] == '*' || s[j] == '+')) {
    ++j;
  } else {
    while (j < s.size() && is_digit(s[j])) ++j;
    if (j == i || j >= s.size() || (s[j] != '.' && s[j] != ')')) return i;
    ++j;
  }
  if (j >= s.size() || !is_space(s[j])) return i;
  return skip_spaces(s, j);
}

// The length of a leading "Step 3:" (any case; the digits, the one separator of ":.)-" and the spaces optional).
std::size_t step_prefix_length(const std::string& s) {
  static const char kWord[] = "step";
  if (s.size() < 4) return 0;
  for (std::size_t k = 0; k < 4; ++k)
    if (std::tolower(static_cast<unsigned char>(s[k])) != kWord[k]) return 0;
  std::size_t i = skip_spaces(s, 4);
  while (i < s.size() && is_digit(s[i])) ++i;
  i = skip_spaces(s, i);
  if (i < s.size() && (s[i] == ':' || s[i] == '.' || s[i] == ')' || s[i] == '-')) ++i;
  return skip_spaces(s, i);
}

// An angle-bracket tag starting at s[at] == '<': "<" spaces ["/"] spaces NAME spaces ">", NAME a letter and at
// most max_rest name characters, the shortest that the closing spaces and '>' follow. Returns the position after
// the '>' (0: no tag there); `closing` and `name` are set on a match.
std::size_t angle_tag_at(const std::string& s, std::size_t at, std::size_t max_rest, bool allow_slash, bool& closing,
                         std::string& name) {
  std::size_t i = skip_spaces(s, at + 1);
  closing = false;
  if (allow_slash && i < s.size() && s[i] == '/') {
    closing = true;
    i = skip_spaces(s, i + 1);
  }
  if (i >= s.size() || !is_letter(s[i])) return 0;
  const std::size_t begin = i;
  for (std::size_t k = 0;; ++k) {  // the name is s[begin, begin + 1 + k)
    const std::size_t end = begin + 1 + k;
    const std::size_t after = skip_spaces(s, end);
    if (after < s.size() && s[after] == '>') {
      name = s.substr(begin, end - begin);
      return after + 1;
    }
    if (k == max_rest || end >= s.size() || !is_name_char(s[end])) return 0;
  }
}

// Tag names in running text: at most this many characters after the first letter.
constexpr std::size_t kMaxTagNameRest = 60;

// A line that is one angle-bracket tag (any name length, opening or closing).
bool is_whole_angle_tag(const std::string& s) {
  bool closing = false;
  std::string name;
  return !s.empty() && s[0] == '<' && angle_tag_at(s, 0, std::string::npos, true, closing, name) == s.size();
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
    if (end == text.size()) break;
    start = end + 1;
  }
  return lines;
}

// Markdown decoration around a heading-like line: leading #'s, list markers, "Step 3:", bold/italic/code marks,
// a trailing colon.
std::string strip_decorations(const std::string& line) {
  std::string s = line.substr(lead_length(line));
  for (bool changed = true; changed;) {
    changed = false;
    const std::string before = s;
    s = trim(s);
    while (!s.empty() && (s.front() == '*' || s.front() == '`')) s.erase(s.begin());
    while (!s.empty() && (s.back() == '*' || s.back() == '`' || s.back() == ':')) s.pop_back();
    s.erase(0, step_prefix_length(s));
    changed = s != before;
  }
  return trim(s);
}

struct Fence {
  std::size_t open_line = 0;  // 0-based index of the opening fence line
  std::size_t body_begin = 0, body_end = 0;  // [begin, end) line indices of the body
  std::size_t indent = 0;
  std::string language;
  bool closed = true;
};

// A tag occurrence outside fences.
struct Tag {
  std::size_t line = 0;  // 0-based
  std::size_t column = 0;
  std::string written;   // as written, e.g. "<Task_Model>" or "### Task model"
  std::string step;      // matched expected step; empty when unknown
  std::string unknown;   // normalized name when unknown
  bool closing = false;
  bool standalone = false;  // alone on its line (apart from decorations)
};

struct Candidate {
  ExtractedBlock block;
  bool strong = false;  // tag alone on its line
  bool unclosed = false;
};

std::optional<Fence> open_fence(const std::string& line, std::size_t index) {
  std::size_t indent = 0;
  while (indent < line.size() && (line[indent] == ' ' || line[indent] == '\t')) ++indent;
  if (indent + 3 > line.size()) return std::nullopt;
  const char c = line[indent];
  if (c != '`' && c != '~') return std::nullopt;
  std::size_t n = indent;
  while (n < line.size() && line[n] == c) ++n;
  if (n - indent < 3) return std::nullopt;
  std::string info = trim(line.substr(n));
  if (c == '`' && info.find('`') != std::string::npos) return std::nullopt;  // inline code, not a fence
  Fence f;
  f.open_line = index;
  f.indent = indent;
  // Only the first word of the info string is the language ("python title=x" -> "python").
  f.language = info.substr(0, info.find_first_of(" \t{"));
  std::transform(f.language.begin(), f.language.end(), f.language.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  f.body_begin = index + 1;
  return f;
}

bool closes_fence(const std::string& line, char c, std::size_t length) {
  const std::string t = trim(line);
  if (t.size() < length) return false;
  return std::all_of(t.begin(), t.end(), [c](char ch) { return ch == c; });
}

std::string fence_text(const std::vector<std::string>& lines, std::size_t begin, std::size_t end, std::size_t indent) {
  while (end > begin && is_blank(lines[end - 1])) --end;
  std::string out;
  for (std::size_t i = begin; i < end; ++i) {
    const std::string& l = lines[i];
    std::size_t k = 0;
    while (k < indent && k < l.size() && (l[k] == ' ' || l[k] == '\t')) ++k;
    out += l.substr(k);
    out += '\n';
  }
  return out;
}

std::string list_tags(const std::vector<std::string>& steps) {
  std::string out;
  for (std::size_t i = 0; i < steps.size(); ++i) out += (i ? ", <" : "<") + steps[i] + ">";
  return out;
}

}  // namespace

std::string normalize_step_name(const std::string& name) {
  std::string out;
  bool sep = false;
  for (char ch : name) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c == ' ' || c == '-' || c == '_' || c == '\t') {
      sep = true;
      continue;
    }
    if (sep && !out.empty()) out += '_';
    sep = false;
    out += static_cast<char>(std::tolower(c));
  }
  return out;
}

std::string Extraction::complaint() const {
  std::string out;
  for (const std::string& p : problems) out += p + "\n";
  return out;
}

Extraction extract_blocks(const std::string& answer, const std::vector<std::string>& steps, bool require_all) {
  require(!steps.empty(), "extract_blocks: the list of expected steps is empty");
  for (const std::string& s : steps) {
    require(is_step_name(s),
            "extract_blocks: step name \"" + s + "\" is not a lower-case identifier");
  }
  Extraction result;
  if (is_blank(answer)) {
    result.problems.push_back("the answer is empty: expected " + list_tags(steps) +
                              ", each followed by a fenced code block");
    return result;
  }

  const auto match_step = [&](const std::string& written) -> std::string {
    const std::string n = normalize_step_name(written);
    for (const std::string& s : steps) {
      if (n == s || compact(n) == compact(s)) return s;
    }
    return "";
  };
  const auto nearest_step = [&](const std::string& normalized) -> std::string {
    std::string best;
    std::size_t best_d = std::string::npos;
    for (const std::string& s : steps) {
      const std::size_t d = edit_distance(compact(normalized), compact(s));
      if (d <= std::max<std::size_t>(2, s.size() / 4) && d < best_d) {
        best = s;
        best_d = d;
      }
    }
    return best;
  };

  const std::vector<std::string> lines = split_lines(answer);

  // Pass 1: fences and tags, in order. Items are fences (index into `fences`) or tags (index into `tags`).
  std::vector<Fence> fences;
  std::vector<Tag> tags;
  struct Item {
    bool is_fence;
    std::size_t index;
  };
  std::vector<Item> items;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    if (auto f = open_fence(line, i)) {
      const std::size_t start = f->indent;
      const char c = line[start];
      std::size_t len = 0;
      while (start + len < line.size() && line[start + len] == c) ++len;
      std::size_t j = i + 1;
      while (j < lines.size() && !closes_fence(lines[j], c, len)) ++j;
      f->body_end = j;
      f->closed = j < lines.size();
      fences.push_back(*f);
      items.push_back({true, fences.size() - 1});
      i = f->closed ? j : lines.size();
      continue;
    }
    const std::string stripped = strip_decorations(line);
    bool found_angle = false;
    const bool bracketed_line = is_whole_angle_tag(stripped);
    for (std::size_t at = line.find('<'); at != std::string::npos; at = line.find('<', at + 1)) {
      std::string name;
      bool closing = false;
      const std::size_t end = angle_tag_at(line, at, kMaxTagNameRest, true, closing, name);
      if (end == 0) continue;
      Tag t;
      t.line = i;
      t.column = at;
      t.written = line.substr(at, end - at);
      t.closing = closing;
      t.standalone = bracketed_line || trim(line) == t.written;
      t.step = match_step(name);
      at = end - 1;  // the next tag starts after this one
      if (t.step.empty()) {
        // A bracketed word inside a sentence is prose (x < y > z, <br>); only a bracketed line is a tag.
        if (!t.standalone) continue;
        t.unknown = normalize_step_name(name);
      }
      found_angle = true;
      tags.push_back(t);
      items.push_back({false, tags.size() - 1});
    }
    if (!found_angle && !stripped.empty() && stripped.size() <= 64) {
      // Heading form without brackets: "### Task model", "**task_model:**", "Step 1: task_model".
      const std::string step = match_step(stripped);
      const bool plain_word = std::all_of(stripped.begin(), stripped.end(), [](char ch) {
        return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == ' ' || ch == '-';
      });
      if (!step.empty() && plain_word) {
        Tag t;
        t.line = i;
        t.written = trim(line);
        t.step = step;
        t.standalone = true;
        tags.push_back(t);
        items.push_back({false, tags.size() - 1});
      }
    }
  }

  // Pass 2: attach each fence to the nearest preceding tag that has none yet.
  std::map<std::string, std::vector<Candidate>> candidates;
  std::map<std::string, std::vector<std::size_t>> tags_without_block;  // step -> 1-based lines
  std::vector<std::pair<std::string, std::size_t>> unknown_with_block;   // (normalized name, line)
  std::vector<std::pair<std::string, std::size_t>> unknown_tags;         // all unknown standalone tags
  std::vector<std::size_t> untagged;                                     // 0-based fence indices
  std::optional<std::size_t> pending;                                    // index into tags

  const auto drop_pending = [&] {
    if (!pending) return;
    const Tag& t = tags[*pending];
    if (!t.step.empty()) tags_without_block[t.step].push_back(t.line + 1);
    pending.reset();
  };
  const auto add_candidate = [&](const Tag& t, ExtractedBlock b, bool unclosed) {
    b.step = t.step;
    b.tag_line = t.line + 1;
    if (t.written != "<" + t.step + ">") {
      result.notes.push_back(fmt::format("line {}: tag {} read as <{}>", t.line + 1, t.written, t.step));
    }
    candidates[t.step].push_back({std::move(b), t.standalone, unclosed});
  };

  for (const Item& item : items) {
    if (!item.is_fence) {
      const Tag& t = tags[item.index];
      if (!t.unknown.empty() && !t.closing) unknown_tags.emplace_back(t.unknown, t.line + 1);
      if (t.closing) {
        // XML style: <step> code </step> without a fence.
        if (pending && tags[*pending].step == t.step && !t.step.empty()) {
          const Tag& open = tags[*pending];
          std::size_t begin = open.line + 1, end = t.line;
          if (t.line == open.line) begin = end;  // same line: nothing between
          if (begin < end && !is_blank(fence_text(lines, begin, end, 0))) {
            ExtractedBlock b;
            b.code = fence_text(lines, begin, end, 0);
            b.code_line = begin + 1;
            result.notes.push_back(fmt::format("step \"{}\" (line {}): no fence; read the text between <{}> and "
                                               "</{}> as the block",
                                               t.step, open.line + 1, t.step, t.step));
            add_candidate(open, std::move(b), false);
            pending.reset();
            continue;
          }
        }
        drop_pending();
        continue;
      }
      drop_pending();
      pending = item.index;
      continue;
    }
    const Fence& f = fences[item.index];
    ExtractedBlock b;
    b.language = f.language;
    b.code_line = f.body_begin + 1;
    b.code = fence_text(lines, f.body_begin, f.body_end, f.indent);
    if (pending) {
      const Tag& t = tags[*pending];
      if (t.step.empty()) {
        unknown_with_block.emplace_back(t.unknown, t.line + 1);
      } else {
        add_candidate(t, std::move(b), !f.closed);
      }
      pending.reset();
      continue;
    }
    // The tag written as the block's first line: ```python / <task_model> / code ... or "# <task_model>".
    std::size_t first = f.body_begin;
    while (first < f.body_end && is_blank(lines[first])) ++first;
    if (first < f.body_end) {
      std::string head = trim(lines[first]);
      if (!head.empty() && head[0] == '#') head = trim(head.substr(head.find_first_not_of('#')));
      std::string name;
      bool closing = false;
      if (!head.empty() && head[0] == '<' &&
          angle_tag_at(head, 0, std::string::npos, false, closing, name) == head.size()) {
        const std::string step = match_step(name);
        if (!step.empty()) {
          b.code = fence_text(lines, first + 1, f.body_end, f.indent);
          b.code_line = first + 2;
          Tag t;
          t.line = first;
          t.written = "<" + step + ">";
          t.step = step;
          t.standalone = true;
          result.notes.push_back(
              fmt::format("line {}: tag <{}> written inside the fenced block; read as its tag", first + 1, step));
          add_candidate(t, std::move(b), !f.closed);
          continue;
        }
      }
    }
    untagged.push_back(item.index);
  }
  drop_pending();

  // A single untagged block answers the single expected step.
  if (steps.size() == 1 && candidates.empty() && untagged.size() == 1 && unknown_with_block.empty()) {
    const Fence& f = fences[untagged.front()];
    Candidate c;
    c.block.step = steps.front();
    c.block.language = f.language;
    c.block.code_line = f.body_begin + 1;
    c.block.tag_line = f.open_line + 1;
    c.block.code = fence_text(lines, f.body_begin, f.body_end, f.indent);
    c.unclosed = !f.closed;
    candidates[steps.front()].push_back(c);
    result.notes.push_back(fmt::format("the block at line {} has no tag; read as <{}>", f.open_line + 1,
                                       steps.front()));
    untagged.clear();
  }

  // Choose one block per step: the last under a standalone tag, else the last.
  static const std::set<std::string> kPythonNames = {"", "python", "py", "python3", "numpy", "ipython"};
  for (auto& [step, list] : candidates) {
    const Candidate* chosen = nullptr;
    for (const Candidate& c : list) {
      if (c.strong || !chosen || !chosen->strong) chosen = &c;
    }
    if (list.size() > 1) {
      std::string where;
      for (const Candidate& c : list) where += (where.empty() ? "" : ", ") + std::to_string(c.block.tag_line);
      result.notes.push_back(fmt::format("step \"{}\" was given {} times (lines {}); used the block at line {}", step,
                                         list.size(), where, chosen->block.tag_line));
    }
    if (chosen->unclosed) {
      result.notes.push_back(fmt::format("the block of step \"{}\" (line {}) has no closing fence; read it to the end "
                                         "of the answer",
                                         step, chosen->block.tag_line));
    }
    if (!kPythonNames.count(chosen->block.language)) {
      result.notes.push_back(fmt::format("the block of step \"{}\" is marked \"{}\"; read as design code", step,
                                         chosen->block.language));
    }
    if (is_blank(chosen->block.code)) {
      result.problems.push_back(fmt::format("step \"{}\": the block after the tag at line {} is empty", step,
                                            chosen->block.tag_line));
      continue;
    }
    result.blocks[step] = chosen->block;
  }

  // Complaints.
  std::set<std::string> explained_unknown;
  const std::string untagged_hint =
      untagged.empty() ? ""
                       : fmt::format("; the fenced block at line {} has no tag before it",
                                     fences[untagged.front()].open_line + 1);
  for (const std::string& step : steps) {
    if (result.blocks.count(step) || candidates.count(step)) continue;
    if (!require_all) continue;
    if (const auto it = tags_without_block.find(step); it != tags_without_block.end()) {
      result.problems.push_back(fmt::format("step \"{}\" has a tag but no fenced block after it (line {}){}", step,
                                            it->second.back(), untagged_hint));
      continue;
    }
    std::vector<std::string> near;
    for (const auto& [name, line] : unknown_tags) {
      if (nearest_step(name) == step && std::find(near.begin(), near.end(), name) == near.end()) {
        near.push_back(name);
        explained_unknown.insert(name);
      }
    }
    if (!near.empty()) {
      std::string found;
      for (const std::string& n : near) found += (found.empty() ? "<" : ", <") + n + ">";
      result.problems.push_back(
          fmt::format("no block for step \"{}\": found tags {} (did you mean {}?)", step, found, step));
      continue;
    }
    result.problems.push_back(fmt::format("no block for step \"{}\": expected a line <{}> followed by a fenced code "
                                          "block (```python ... ```){}",
                                          step, step, untagged_hint));
  }
  for (const auto& [name, line] : unknown_with_block) {
    if (explained_unknown.count(name)) continue;
    const std::string near = nearest_step(name);
    result.problems.push_back(fmt::format("unexpected step <{}> (line {}): this answer should contain only {}{}", name,
                                          line, list_tags(steps),
                                          near.empty() ? "" : " (did you mean <" + near + ">?)"));
  }
  if (!require_all && result.blocks.empty() && result.problems.empty()) {
    result.problems.push_back("the answer contains no block for any of the steps " + list_tags(steps) +
                              ": write the step's tag on its own line, then a fenced code block" + untagged_hint);
  }
  return result;
}

}  // namespace mcv::synth

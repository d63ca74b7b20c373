#include "synth/design.h"

#include <algorithm>
#include <cctype>
#include <sstream>

#include "core/error.h"
#include "core/suggest.h"
#include "lang/parser.h"

namespace mcv::synth {
namespace {

const char* const kBlankTrackingConverter =
    "def tau(measured_arm_position):\n"
    "    return np.zeros(len(measured_arm_position))\n";

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    while (!line.empty() && (line.back() == ' ' || line.back() == '\t' || line.back() == '\r')) line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

bool blank_line(const std::string& l) { return l.find_first_not_of(" \t") == std::string::npos; }
bool top_level(const std::string& l) { return !l.empty() && l[0] != ' ' && l[0] != '\t'; }
bool comment_line(const std::string& l) {
  const auto p = l.find_first_not_of(" \t");
  return p != std::string::npos && l[p] == '#';
}

// Change of bracket depth over a line, skipping string literals and comments (enough to keep the continuation
// lines of a multi-line expression with its statement).
int bracket_delta(const std::string& l) {
  int d = 0;
  char quote = 0;
  for (std::size_t i = 0; i < l.size(); ++i) {
    const char c = l[i];
    if (quote) {
      if (c == '\\') ++i;
      else if (c == quote) quote = 0;
    } else if (c == '\'' || c == '"') {
      quote = c;
    } else if (c == '#') {
      break;
    } else if (c == '(' || c == '[' || c == '{') {
      ++d;
    } else if (c == ')' || c == ']' || c == '}') {
      --d;
    }
  }
  return d;
}

// The def name of a top-level "def NAME(" line, or "".
std::string def_name(const std::string& l) {
  if (l.rfind("def", 0) != 0 || l.size() < 4 || (l[3] != ' ' && l[3] != '\t')) return "";
  std::size_t b = l.find_first_not_of(" \t", 3);
  if (b == std::string::npos) return "";
  std::size_t e = b;
  while (e < l.size() && (std::isalnum(static_cast<unsigned char>(l[e])) || l[e] == '_')) ++e;
  return l.substr(b, e - b);
}

struct Chunk {
  std::string def;  // def name, or "" for any other top-level statement or comment
  std::vector<std::string> lines;
};

// Splits a block into top-level chunks: each def with the comment lines directly above it and its body, and each
// other statement with its continuation lines. Blank lines between chunks are dropped.
std::vector<Chunk> split_chunks(const std::string& text) {
  const std::vector<std::string> lines = split_lines(text);
  std::vector<Chunk> chunks;
  std::vector<std::string> pending_comments;
  int depth = 0;
  auto flush_comments = [&] {
    for (const std::string& c : pending_comments) chunks.push_back({"", {c}});
    pending_comments.clear();
  };
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    const bool continues = depth > 0 || !top_level(l) || blank_line(l);
    if (continues && !chunks.empty() && pending_comments.empty()) {
      chunks.back().lines.push_back(l);
      depth += bracket_delta(l);
      continue;
    }
    if (blank_line(l)) {
      flush_comments();
      continue;
    }
    if (comment_line(l)) {
      // A column-0 comment inside a def body stays with the def.
      std::size_t j = i + 1;
      while (j < lines.size() && (blank_line(lines[j]) || comment_line(lines[j]))) ++j;
      if (!chunks.empty() && !chunks.back().def.empty() && pending_comments.empty() && j < lines.size() &&
          !top_level(lines[j])) {
        chunks.back().lines.push_back(l);
      } else {
        pending_comments.push_back(l);
      }
      continue;
    }
    Chunk c{def_name(l), {}};
    if (!c.def.empty()) {
      c.lines = pending_comments;
      pending_comments.clear();
    } else {
      flush_comments();
    }
    c.lines.push_back(l);
    depth = std::max(0, bracket_delta(l));
    chunks.push_back(std::move(c));
  }
  flush_comments();
  for (Chunk& c : chunks)
    while (!c.lines.empty() && blank_line(c.lines.back())) c.lines.pop_back();
  return chunks;
}

std::string join_chunks(const std::vector<Chunk>& chunks) {
  std::string out;
  bool previous_def = false;
  for (std::size_t i = 0; i < chunks.size(); ++i) {
    const bool is_def = !chunks[i].def.empty();
    if (i > 0 && (is_def || previous_def)) out += "\n";  // one blank line around defs
    for (const std::string& l : chunks[i].lines) out += l + "\n";
    previous_def = is_def;
  }
  return out;
}

// Lines without trailing whitespace, without blank lines at both ends, each ending with "\n".
std::string normalized(const std::string& text) {
  std::vector<std::string> lines = split_lines(text);
  while (!lines.empty() && blank_line(lines.back())) lines.pop_back();
  std::size_t first = 0;
  while (first < lines.size() && blank_line(lines[first])) ++first;
  std::string out;
  for (std::size_t i = first; i < lines.size(); ++i) out += (blank_line(lines[i]) ? "" : lines[i]) + "\n";
  return out;
}

// The header line of a step in canonical_text(): kHeaderPrefix + step + kHeaderSuffix.
const std::string kHeaderPrefix = "# --- step: ";
const std::string kHeaderSuffix = " ---";

void require_step(const std::string& step) {
  const auto& names = Design::step_names();
  if (std::find(names.begin(), names.end(), step) != names.end()) return;
  const std::string hint = did_you_mean(step, names);
  throw InputError("unknown design step \"" + step + "\"" + (hint.empty() ? "" : "; " + hint) + " (steps: " +
                   join_names(names) + ")");
}

}  // namespace

const std::vector<std::string>& Design::step_names() {
  static const std::vector<std::string> names = {"task_model",     "tracking_model",     "task_controller",
                                                 "tracking_controller", "task_converter", "tracking_converter",
                                                 "metrics"};
  return names;
}

bool Design::is_function_step(const std::string& step) {
  return step == "task_converter" || step == "tracking_converter" || step == "metrics";
}

Design Design::blank() {
  Design d;
  for (const std::string& s : step_names()) d.steps_[s] = "";
  d.steps_["task_model"] = "task_model = setup_placeholder_model()\n";
  d.steps_["tracking_model"] = "tracking_model = setup_arm_model(arm_type)\n";
  d.steps_["task_controller"] = "task_controller = None\n";
  d.steps_["tracking_controller"] = "tracking_controller = IdentityController(tracking_model)\n";
  d.steps_["tracking_converter"] = kBlankTrackingConverter;
  return d;
}

const std::string& Design::text(const std::string& step) const {
  require_step(step);
  static const std::string empty;
  auto it = steps_.find(step);
  return it == steps_.end() ? empty : it->second;
}

void Design::replace_step(const std::string& step, const std::string& text) {
  require_step(step);
  steps_[step] = normalized(text);
}

void Design::replace_functions(const std::string& step, const std::string& text) {
  require_step(step);
  if (!is_function_step(step))
    throw InputError("replace_functions: step \"" + step +
                     "\" is not a converter step (task_converter, tracking_converter, metrics); replace it whole");
  lang::parse_module(text, step);  // throws LangError with the step, line and column
  std::vector<Chunk> current = split_chunks(steps_[step]);
  std::vector<Chunk> header, added;
  for (Chunk& c : split_chunks(text)) {
    if (c.def.empty()) {
      const bool present = std::any_of(current.begin(), current.end(),
                                       [&](const Chunk& o) { return o.def.empty() && o.lines == c.lines; });
      if (!present) header.push_back(std::move(c));
      continue;
    }
    auto same = std::find_if(current.begin(), current.end(), [&](const Chunk& o) { return o.def == c.def; });
    if (same != current.end()) *same = std::move(c);
    else added.push_back(std::move(c));
  }
  // New non-def lines go after the existing ones and before the first def; new defs go last.
  auto first_def = std::find_if(current.begin(), current.end(), [](const Chunk& c) { return !c.def.empty(); });
  current.insert(first_def, header.begin(), header.end());
  current.insert(current.end(), added.begin(), added.end());
  steps_[step] = normalized(join_chunks(current));
}

Design Design::from_canonical_text(const std::string& text, const std::string& where) {
  const std::string& prefix = kHeaderPrefix;
  const std::string& suffix = kHeaderSuffix;
  Design d;
  for (const std::string& s : step_names()) d.steps_[s] = "";
  const std::vector<std::string> lines = split_lines(text);
  const auto& names = step_names();
  std::size_t next = 0;  // index into names of the header expected next
  std::string current;
  std::string body;
  auto flush = [&] {
    if (!current.empty()) d.steps_[current] = normalized(body);
    body.clear();
  };
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    const bool header = line.compare(0, prefix.size(), prefix) == 0 && line.size() > prefix.size() + suffix.size() &&
                        line.compare(line.size() - suffix.size(), suffix.size(), suffix) == 0;
    if (!header) {
      if (current.empty() && !blank_line(line))
        throw InputError(where + ": line " + std::to_string(i + 1) + ": expected the header \"" + prefix + names[0] +
                         suffix + "\" before any design text");
      body += line + "\n";
      continue;
    }
    const std::string step = line.substr(prefix.size(), line.size() - prefix.size() - suffix.size());
    if (next >= names.size() || step != names[next])
      throw InputError(where + ": line " + std::to_string(i + 1) + ": expected the header of step \"" +
                       (next < names.size() ? names[next] : std::string("(none: all steps seen)")) + "\", found \"" +
                       step + "\" (steps appear once each, in the order " +
                       [&] {
                         std::string l;
                         for (const std::string& n : names) l += (l.empty() ? "" : ", ") + n;
                         return l;
                       }() +
                       ")");
    flush();
    current = step;
    ++next;
  }
  flush();
  if (next != names.size())
    throw InputError(where + ": the design ends before the header of step \"" + names[next] + "\"");
  return d;
}

std::string Design::canonical_text() const {
  std::string out;
  for (const std::string& s : step_names()) {
    out += kHeaderPrefix + s + kHeaderSuffix + "\n";
    out += normalized(text(s));
  }
  return out;
}

}  // namespace mcv::synth

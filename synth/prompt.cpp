#include "synth/prompt.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <set>

#include "core/error.h"
#include "core/io.h"

#ifndef MCVERIFY_PROMPTS_DIR
#error "MCVERIFY_PROMPTS_DIR must be defined by the build (synth/CMakeLists.txt)"
#endif

namespace mcv::synth {

namespace {

bool is_identifier(const std::string& s) {
  if (s.empty() || !(std::islower(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '_';
  });
}

struct Occurrence {
  std::size_t begin, end;  // byte range of "{{ ... }}"
  std::size_t line;        // 1-based
  std::string name;
};

std::vector<Occurrence> scan(const PromptText& p) {
  std::vector<Occurrence> out;
  const std::string& t = p.text;
  std::size_t line = 1, line_checked = 0;
  for (std::size_t pos = t.find("{{"); pos != std::string::npos; pos = t.find("{{", pos)) {
    line += static_cast<std::size_t>(std::count(t.begin() + static_cast<std::ptrdiff_t>(line_checked),
                                                t.begin() + static_cast<std::ptrdiff_t>(pos), '\n'));
    line_checked = pos;
    const std::size_t close = t.find("}}", pos + 2);
    const std::size_t eol = t.find('\n', pos);
    if (close == std::string::npos || (eol != std::string::npos && close > eol)) {
      throw InputError(p.path + ": line " + std::to_string(line) +
                       ": unclosed placeholder: \"{{\" without \"}}\" on the same line");
    }
    std::string inner = t.substr(pos + 2, close - pos - 2);
    const auto b = inner.find_first_not_of(' ');
    const auto e = inner.find_last_not_of(' ');
    const std::string name = b == std::string::npos ? "" : inner.substr(b, e - b + 1);
    if (!is_identifier(name)) {
      throw InputError(p.path + ": line " + std::to_string(line) + ": malformed placeholder {{" + inner +
                       "}}: expected {{name}} with a lower-case identifier");
    }
    out.push_back({pos, close + 2, line, name});
    pos = close + 2;
  }
  return out;
}

std::string join_keys(const std::map<std::string, std::string>& m) {
  std::string out;
  for (const auto& [k, v] : m) out += (out.empty() ? "" : ", ") + k;
  return out.empty() ? "none" : out;
}

}  // namespace

std::string default_prompts_dir() {
  const char* data = std::getenv("MCVERIFY_DATA_DIR");
  if (data && *data) return (std::filesystem::path(data) / "prompts").string();
  return MCVERIFY_PROMPTS_DIR;
}

std::vector<std::string> PromptText::placeholders() const {
  std::vector<std::string> names;
  for (const Occurrence& o : scan(*this)) {
    if (std::find(names.begin(), names.end(), o.name) == names.end()) names.push_back(o.name);
  }
  return names;
}

PromptText load_prompt(const std::string& name, const std::string& dir) {
  require(is_identifier(name), "prompt name \"" + name + "\": expected a lower-case identifier (file <name>.md)");
  const std::string path = (std::filesystem::path(dir) / (name + ".md")).string();
  return {path, read_text_file(path)};
}

std::string render_prompt(const PromptText& prompt, const std::map<std::string, std::string>& values) {
  const std::vector<Occurrence> occ = scan(prompt);
  std::set<std::string> used;
  std::string out;
  std::size_t at = 0;
  for (const Occurrence& o : occ) {
    const auto it = values.find(o.name);
    if (it == values.end()) {
      throw InputError(prompt.path + ": line " + std::to_string(o.line) + ": placeholder {{" + o.name +
                       "}} has no value (values given: " + join_keys(values) + ")");
    }
    out.append(prompt.text, at, o.begin - at);
    out += it->second;
    at = o.end;
    used.insert(o.name);
  }
  out.append(prompt.text, at, std::string::npos);
  for (const auto& [k, v] : values) {
    if (!used.count(k)) {
      throw InputError(prompt.path + ": a value was given for {{" + k + "}} but the text has no such placeholder");
    }
  }
  return out;
}

}  // namespace mcv::synth

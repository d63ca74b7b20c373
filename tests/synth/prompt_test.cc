#include "synth/prompt.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <set>

#include "core/error.h"
#include "core/io.h"
#include "test_util.h"

namespace mcv::synth {
namespace {

using testing::expect_throw_containing;
using testing::TempDir;

struct PromptSpec {
  std::string name;
  std::set<std::string> placeholders;
  std::vector<std::string> steps;  // tags the text must ask for
};

// The table of prompts/README.md.
const std::vector<PromptSpec> kPrompts = {
    {"system", {}, {}},
    {"mode_full", {}, {}},
    {"mode_template", {}, {}},
    {"mode_hierarchy", {}, {}},
    {"mode_api", {}, {}},
    // The openings' step lists are the {{steps}} placeholder: the prompt mode decides them (synth/synthesize.cpp).
    {"strategy", {"task_description", "measurements", "template_catalogue", "steps"}, {}},
    {"strategy_reflection", {"errors", "current_design"}, {}},
    {"strategy_summary", {"current_design"}, {}},
    {"data_flow", {"task_description", "summary", "current_design", "measurements", "template_catalogue", "steps"}, {}},
    {"data_flow_reflection", {"errors", "current_design"}, {}},
    {"data_flow_summary", {"current_design"}, {}},
    {"parameters", {"task_description", "summary", "current_design", "metrics", "counterexamples", "steps"}, {}},
    {"parameters_reflection", {"errors", "counterexamples", "metrics", "current_design"}, {}},
    {"parameters_summary", {"current_design"}, {}},
};

const std::string kPromptsDir = "prompts";  // tests run from the repository root

TEST(Prompts, EveryFileHasItsDocumentedPlaceholdersAndSteps) {
  std::set<std::string> listed;
  for (const PromptSpec& spec : kPrompts) {
    listed.insert(spec.name + ".md");
    const PromptText p = load_prompt(spec.name, kPromptsDir);
    const std::vector<std::string> names = p.placeholders();
    EXPECT_EQ(std::set<std::string>(names.begin(), names.end()), spec.placeholders) << p.path;
    std::map<std::string, std::string> values;
    for (const std::string& n : spec.placeholders) values[n] = "<<value of " + n + ">>";
    const std::string text = render_prompt(p, values);
    EXPECT_EQ(text.find("{{"), std::string::npos) << p.path;
    for (const std::string& n : spec.placeholders) EXPECT_NE(text.find("<<value of " + n + ">>"), std::string::npos);
    for (const std::string& step : spec.steps) {
      EXPECT_NE(text.find("\n<" + step + ">\n"), std::string::npos) << p.path << " must ask for <" << step << ">";
    }
  }
  for (const auto& entry : std::filesystem::directory_iterator(kPromptsDir)) {
    const std::string file = entry.path().filename().string();
    if (file == "README.md") continue;
    EXPECT_TRUE(listed.count(file)) << file << " is not in the table";
  }
}

TEST(Prompts, TextsCarryTheDesignPrinciplesAndChecklists) {
  const std::string system = load_prompt("system", kPromptsDir).text;
  for (const char* must : {"simplified model", "joint torques", "constraints", "rotation first", "placeholders"}) {
    EXPECT_NE(system.find(must), std::string::npos) << "system.md lacks \"" << must << "\"";
  }
  for (const char* file : {"strategy_reflection", "data_flow_reflection", "parameters_reflection"}) {
    const std::string t = load_prompt(file, kPromptsDir).text;
    EXPECT_NE(t.find("rotation"), std::string::npos) << file;
    EXPECT_NE(t.find("placeholders"), std::string::npos) << file;
  }
  const std::string sr = load_prompt("strategy_reflection", kPromptsDir).text;
  for (const char* must : {"dimensions", "sign", "dropped", "invented"}) {
    EXPECT_NE(sr.find(must), std::string::npos) << "strategy_reflection.md lacks \"" << must << "\"";
  }
}

TEST(Prompts, MissingValueNamesFileLineAndPlaceholder) {
  const PromptText p = load_prompt("strategy", kPromptsDir);
  expect_throw_containing<InputError>(
      [&] { render_prompt(p, {{"task_description", "balance"}, {"measurements", "m"}}); },
      {"prompts/strategy.md: line 10: placeholder {{template_catalogue}} has no value",
       "values given: measurements, task_description"});
}

TEST(Prompts, UnusedValueIsAnError) {
  const PromptText p{"inline.md", "Hello {{name}}."};
  EXPECT_EQ(render_prompt(p, {{"name", "world"}}), "Hello world.");
  expect_throw_containing<InputError>([&] { render_prompt(p, {{"name", "w"}, {"nmae", "x"}}); },
                                      {"inline.md: a value was given for {{nmae}}", "no such placeholder"});
}

TEST(Prompts, ValuesAreNotRescannedAndSpacesAreAllowed) {
  const PromptText p{"inline.md", "a {{ x }} b {{y}} c {{x}}"};
  EXPECT_EQ(render_prompt(p, {{"x", "{{y}}"}, {"y", "Y"}}), "a {{y}} b Y c {{y}}");
  EXPECT_EQ(p.placeholders(), (std::vector<std::string>{"x", "y"}));
}

TEST(Prompts, MalformedPlaceholdersAreRejected) {
  expect_throw_containing<InputError>([] { PromptText{"p.md", "one\n{{task description}}\n"}.placeholders(); },
                                      {"p.md: line 2: malformed placeholder {{task description}}"});
  expect_throw_containing<InputError>([] { PromptText{"p.md", "a {{x\n}}"}.placeholders(); },
                                      {"p.md: line 1: unclosed placeholder"});
  expect_throw_containing<InputError>([] { render_prompt(PromptText{"p.md", "{{Name}}"}, {}); },
                                      {"malformed placeholder {{Name}}"});
}

TEST(Prompts, LoadErrorsNameThePath) {
  expect_throw_containing<InputError>([] { load_prompt("no_such_prompt", "prompts"); },
                                      {"prompts/no_such_prompt.md", "cannot open"});
  expect_throw_containing<InputError>([] { load_prompt("../etc/passwd", "prompts"); },
                                      {"expected a lower-case identifier"});
}

TEST(Prompts, DataDirEnvironmentOverridesTheDefault) {
  const char* old = std::getenv("MCVERIFY_DATA_DIR");
  const std::string saved = old ? old : "";
  ::unsetenv("MCVERIFY_DATA_DIR");
  const std::string builtin = default_prompts_dir();
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(builtin) / "strategy.md")) << builtin;
  TempDir dir;
  make_directories(dir.file("prompts"));
  write_file_atomic(dir.file("prompts/strategy.md"), "custom {{task_description}}");
  ::setenv("MCVERIFY_DATA_DIR", dir.str().c_str(), 1);
  EXPECT_EQ(default_prompts_dir(), dir.file("prompts"));
  EXPECT_EQ(render_prompt(load_prompt("strategy"), {{"task_description", "t"}}), "custom t");
  if (old) {
    ::setenv("MCVERIFY_DATA_DIR", saved.c_str(), 1);
  } else {
    ::unsetenv("MCVERIFY_DATA_DIR");
  }
}

}  // namespace
}  // namespace mcv::synth

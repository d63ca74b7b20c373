#include "synth/extract.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "core/error.h"
#include "core/io.h"
#include "core/rng.h"
#include "test_util.h"

namespace mcv::synth {
namespace {

const std::vector<std::string> kStrategy = {"task_model", "tracking_model", "task_controller", "tracking_controller"};

std::string answer(const std::string& name) { return read_text_file("tests/synth/data/answers/" + name + ".md"); }

bool has_note(const Extraction& x, const std::string& fragment) {
  return std::any_of(x.notes.begin(), x.notes.end(),
                     [&](const std::string& n) { return n.find(fragment) != std::string::npos; });
}

std::string dump(const Extraction& x) {
  std::string s = "blocks:";
  for (const auto& [k, b] : x.blocks) s += " " + k + "@" + std::to_string(b.tag_line);
  s += "\nnotes:\n";
  for (const auto& n : x.notes) s += "  " + n + "\n";
  s += "problems:\n" + x.complaint();
  return s;
}

void expect_all_strategy_blocks(const Extraction& x) {
  EXPECT_TRUE(x.ok()) << dump(x);
  for (const std::string& s : kStrategy) EXPECT_EQ(x.blocks.count(s), 1u) << s << "\n" << dump(x);
}

TEST(Extract, CleanAnswer) {
  const Extraction x = extract_blocks(answer("01_clean"), kStrategy);
  expect_all_strategy_blocks(x);
  EXPECT_TRUE(x.notes.empty()) << dump(x);
  const ExtractedBlock& b = x.blocks.at("task_controller");
  EXPECT_EQ(b.code, "task_controller = LQR(Q=np.diag([100.0, 10.0, 1.0, 1.0]), R=np.array([[0.1]]))\n");
  EXPECT_EQ(b.language, "python");
  EXPECT_EQ(b.tag_line, 21u);
  EXPECT_EQ(b.code_line, 23u);
  EXPECT_EQ(x.blocks.at("task_model").code_line, 3u);
  EXPECT_NE(x.blocks.at("task_model").code.find("task_model = LinearModel("), std::string::npos);
}

TEST(Extract, MissingLanguageTagAndProse) {
  const Extraction x = extract_blocks(answer("02_no_language_tag_and_prose"), kStrategy);
  expect_all_strategy_blocks(x);
  EXPECT_TRUE(x.notes.empty()) << dump(x);
  EXPECT_EQ(x.blocks.at("tracking_model").code, "tracking_model = ArmModel()\n");
  EXPECT_EQ(x.blocks.at("tracking_model").language, "");
}

TEST(Extract, TagCaseSpacesAndDecorations) {
  const Extraction x = extract_blocks(answer("03_case_and_spacing"), kStrategy);
  expect_all_strategy_blocks(x);
  EXPECT_TRUE(has_note(x, "tag <Task_Model> read as <task_model>")) << dump(x);
  EXPECT_TRUE(has_note(x, "tag < tracking model > read as <tracking_model>")) << dump(x);
  EXPECT_TRUE(has_note(x, "tag <TRACKING-CONTROLLER> read as <tracking_controller>")) << dump(x);
  EXPECT_EQ(x.blocks.at("task_model").language, "python");  // "Python" lower-cased
  EXPECT_EQ(x.blocks.at("task_controller").code, "task_controller = LQR(Q=np.eye(4), R=np.eye(1))\n");
}

TEST(Extract, HeadingVariantsAndTildeFences) {
  const Extraction x = extract_blocks(answer("04_heading_variants"), kStrategy);
  expect_all_strategy_blocks(x);
  EXPECT_EQ(x.blocks.at("task_model").tag_line, 3u);
  EXPECT_EQ(x.blocks.at("tracking_model").code, "tracking_model = ArmModel()\n");
  EXPECT_EQ(x.blocks.at("task_controller").tag_line, 13u);
  EXPECT_EQ(x.blocks.at("tracking_controller").code, "tracking_controller = JointStiffness(stiffness=np.full(7, 40.0))\n");
}

TEST(Extract, RepeatedBlockLastWins) {
  const Extraction x = extract_blocks(answer("05_repeated_block"), kStrategy);
  expect_all_strategy_blocks(x);
  EXPECT_NE(x.blocks.at("task_model").code.find("[15.7, 0, 0, 0]"), std::string::npos) << "the corrected block";
  EXPECT_EQ(x.blocks.at("task_model").tag_line, 26u);
  EXPECT_TRUE(has_note(x, "step \"task_model\" was given 2 times (lines 1, 26); used the block at line 26")) << dump(x);
}

TEST(Extract, MissingClosingFenceAtEnd) {
  const Extraction x = extract_blocks(answer("06_unclosed_final_fence"), kStrategy);
  expect_all_strategy_blocks(x);
  EXPECT_TRUE(has_note(x, "the block of step \"tracking_controller\" (line 16) has no closing fence")) << dump(x);
  EXPECT_EQ(x.blocks.at("tracking_controller").code,
            "tracking_controller = PoseForceController(force_axes=[0, 0, 0, 1, 0, 0],\n"
            "                                          stiffness=np.diag([50, 50, 50, 800, 800, 800]))\n");
}

TEST(Extract, MisspeltTagGetsDidYouMean) {
  const Extraction x = extract_blocks(answer("07_typo_tag"), kStrategy);
  ASSERT_EQ(x.problems.size(), 1u) << dump(x);
  EXPECT_EQ(x.problems[0], "no block for step \"task_model\": found tags <task_modle> (did you mean task_model?)");
  EXPECT_EQ(x.blocks.size(), 3u);  // the other steps are still accepted
}

TEST(Extract, TagWithoutBlockNamesTheLine) {
  const Extraction x = extract_blocks(answer("08_tag_without_block"), kStrategy);
  ASSERT_EQ(x.problems.size(), 1u) << dump(x);
  EXPECT_EQ(x.problems[0], "step \"tracking_model\" has a tag but no fenced block after it (line 6)");
}

TEST(Extract, UnexpectedStepIsNamed) {
  const Extraction x = extract_blocks(answer("09_unexpected_step"), kStrategy);
  ASSERT_EQ(x.problems.size(), 1u) << dump(x);
  EXPECT_EQ(x.problems[0],
            "unexpected step <task_converter> (line 23): this answer should contain only <task_model>, "
            "<tracking_model>, <task_controller>, <tracking_controller>");
  EXPECT_EQ(x.blocks.size(), 4u);
}

TEST(Extract, TagWrittenInsideTheBlock) {
  const Extraction x = extract_blocks(answer("10_tag_inside_fence"), kStrategy);
  expect_all_strategy_blocks(x);
  EXPECT_EQ(x.blocks.at("tracking_model").code, "tracking_model = ArmModel()\n");
  EXPECT_EQ(x.blocks.at("task_model").code_line, 5u);
  EXPECT_TRUE(has_note(x, "line 4: tag <task_model> written inside the fenced block")) << dump(x);
  EXPECT_TRUE(has_note(x, "line 9: tag <tracking_model> written inside the fenced block")) << dump(x);
}

TEST(Extract, XmlStyleWithAndWithoutFences) {
  const Extraction x = extract_blocks(answer("11_xml_style"), kStrategy);
  expect_all_strategy_blocks(x);
  EXPECT_EQ(x.blocks.at("task_model").code,
            "A = np.array([[0, 1], [15.7, 0]])\nB = np.array([[0], [-1.6]])\n"
            "task_model = LinearModel(A=A, B=B, C=np.eye(2), D=np.zeros((2, 1)))\n");
  EXPECT_EQ(x.blocks.at("task_model").code_line, 2u);
  EXPECT_TRUE(has_note(x, "no fence; read the text between <task_model> and </task_model>")) << dump(x);
  EXPECT_EQ(x.notes.size(), 1u) << dump(x);
}

TEST(Extract, IndentedFencesInAList) {
  const Extraction x = extract_blocks(answer("12_indented_in_list"), kStrategy);
  expect_all_strategy_blocks(x);
  EXPECT_EQ(x.blocks.at("task_controller").code,
            "task_controller = LQR(Q=np.diag([100, 1]),\n                      R=np.array([[0.1]]))\n");
}

TEST(Extract, SingleUntaggedBlockAnswersTheOnlyStep) {
  for (bool require_all : {true, false}) {
    const Extraction x = extract_blocks(answer("13_reflection_single_untagged"), {"task_converter"}, require_all);
    ASSERT_TRUE(x.ok()) << dump(x);
    EXPECT_NE(x.blocks.at("task_converter").code.find("x = measured_ee_pose[3]"), std::string::npos);
    EXPECT_TRUE(has_note(x, "the block at line 4 has no tag; read as <task_converter>")) << dump(x);
  }
  // With two steps expected, an untagged block is not guessed.
  const Extraction two = extract_blocks(answer("13_reflection_single_untagged"), {"task_converter", "tracking_converter"});
  ASSERT_EQ(two.problems.size(), 2u) << dump(two);
  EXPECT_EQ(two.problems[0],
            "no block for step \"task_converter\": expected a line <task_converter> followed by a fenced code block "
            "(```python ... ```); the fenced block at line 4 has no tag before it");
}

TEST(Extract, TagOnItsOwnLineBeatsAMentionInProse) {
  const Extraction x = extract_blocks(answer("14_mentions_in_prose"), kStrategy);
  expect_all_strategy_blocks(x);
  EXPECT_NE(x.blocks.at("task_model").code.find("LinearModel"), std::string::npos) << dump(x);
  EXPECT_EQ(x.blocks.at("task_model").tag_line, 3u);
}

TEST(Extract, NonPythonBlockIsNoted) {
  const Extraction x = extract_blocks(answer("15_parameters_json"), {"metrics", "parameters"});
  ASSERT_TRUE(x.ok()) << dump(x);
  EXPECT_TRUE(has_note(x, "the block of step \"parameters\" is marked \"json\"")) << dump(x);
  EXPECT_EQ(x.blocks.at("metrics").code, "metrics = [\"pole_angle\", \"cart_position\", \"task_control_force\"]\n");
}

TEST(Extract, ReflectionTurnNeedsOnlySomeSteps) {
  const Extraction x = extract_blocks("<task_controller>\n```python\nK = 1\n```\n", kStrategy, false);
  EXPECT_TRUE(x.ok()) << dump(x);
  EXPECT_EQ(x.blocks.size(), 1u);
  const Extraction none = extract_blocks("I am not sure what to change.", kStrategy, false);
  ASSERT_EQ(none.problems.size(), 1u);
  EXPECT_NE(none.problems[0].find("the answer contains no block for any of the steps <task_model>"),
            std::string::npos);
}

TEST(Extract, EmptyAnswerAndEmptyBlock) {
  const Extraction empty = extract_blocks("  \n\n", kStrategy);
  ASSERT_EQ(empty.problems.size(), 1u);
  EXPECT_NE(empty.problems[0].find("the answer is empty"), std::string::npos);
  const Extraction blank = extract_blocks("<task_model>\n```python\n\n```\n", {"task_model"});
  ASSERT_EQ(blank.problems.size(), 1u) << dump(blank);
  EXPECT_EQ(blank.problems[0], "step \"task_model\": the block after the tag at line 1 is empty");
}

TEST(Extract, WindowsLineEndingsAndCompactTag) {
  const Extraction x = extract_blocks("<taskmodel>\r\n```python\r\nA = 1\r\n```\r\n", {"task_model"});
  ASSERT_TRUE(x.ok()) << dump(x);
  EXPECT_EQ(x.blocks.at("task_model").code, "A = 1\n");
  EXPECT_TRUE(has_note(x, "tag <taskmodel> read as <task_model>"));
}

TEST(Extract, ProseAngleBracketsAreNotTags) {
  const Extraction x =
      extract_blocks("Since a < b > c holds, see <br> below.\n<task_model>\n```python\nA = 1\n```\n", {"task_model"});
  EXPECT_TRUE(x.ok()) << dump(x);
  EXPECT_TRUE(x.notes.empty()) << dump(x);
}

TEST(Extract, RejectsBadStepLists) {
  testing::expect_throw_containing<InputError>([] { extract_blocks("x", {}); }, {"list of expected steps is empty"});
  testing::expect_throw_containing<InputError>([] { extract_blocks("x", {"Task Model"}); },
                                               {"\"Task Model\" is not a lower-case identifier"});
}

TEST(Extract, NormalizesNames) {  // distances: tests/core/suggest_test.cc
  EXPECT_EQ(normalize_step_name("  Task -- Model_ "), "task_model");
  EXPECT_EQ(normalize_step_name("TRACKING_CONTROLLER"), "tracking_controller");
}

// Robustness: mutated answers (characters that matter to the grammar inserted, deleted, duplicated) never
// throw, and every accepted block belongs to an expected step with non-blank code.
TEST(Extract, MutatedAnswersNeverThrow) {
  const std::vector<std::string> seeds = {answer("01_clean"), answer("04_heading_variants"), answer("11_xml_style"),
                                          answer("12_indented_in_list")};
  const std::string alphabet = "<>`~\n_ #*:/-";
  constexpr int kCases = 3000;  // a few ms each at most; enough to hit every branch several times
  for (int i = 0; i < kCases; ++i) {
    Rng rng = sample_stream(2024, static_cast<std::uint64_t>(i));
    std::string text = seeds[rng() % seeds.size()];
    const int edits = 1 + static_cast<int>(rng() % 8);
    for (int e = 0; e < edits && !text.empty(); ++e) {
      const std::size_t pos = rng() % text.size();
      switch (rng() % 3) {
        case 0: text.insert(pos, 1, alphabet[rng() % alphabet.size()]); break;
        case 1: text.erase(pos, 1 + rng() % 5); break;
        default: text.insert(pos, text.substr(pos, rng() % 40)); break;
      }
    }
    Extraction x;
    ASSERT_NO_THROW(x = extract_blocks(text, kStrategy)) << "case " << i;
    for (const auto& [step, block] : x.blocks) {
      EXPECT_NE(std::find(kStrategy.begin(), kStrategy.end(), step), kStrategy.end()) << "case " << i;
      EXPECT_FALSE(block.code.empty()) << "case " << i;
    }
    EXPECT_TRUE(x.ok() || !x.complaint().empty()) << "case " << i;
  }
}

}  // namespace
}  // namespace mcv::synth

// "Did you mean": the distance is optimal string alignment, the suggestion reads as a typo or is absent.

#include "core/suggest.h"

#include <gtest/gtest.h>

namespace mcv {
namespace {

TEST(EditDistance, CountsInsertionsDeletionsSubstitutionsAndTranspositions) {
  EXPECT_EQ(edit_distance("", "abc"), 3u);
  EXPECT_EQ(edit_distance("abc", ""), 3u);
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(edit_distance("duraton", "duration"), 1u);        // insertion
  EXPECT_EQ(edit_distance("confidnce", "confidence"), 1u);    // insertion
  EXPECT_EQ(edit_distance("task_modle", "task_model"), 1u);   // one transposition (Levenshtein: 2)
  EXPECT_EQ(edit_distance("angle_tolerence", "angle_tolerance"), 1u);
  EXPECT_EQ(edit_distance("ca", "abc"), 3u);  // optimal string alignment: no substring edited twice
  // Symmetric on a spread of pairs.
  const char* words[] = {"", "a", "ab", "ba", "pole_mas", "pole_mass", "seed", "samples", "--inptu", "--input"};
  for (const char* a : words)
    for (const char* b : words) EXPECT_EQ(edit_distance(a, b), edit_distance(b, a)) << a << " / " << b;
}

TEST(ClosestMatch, SuggestsTyposOnly) {
  const std::vector<std::string> top = {"name", "description", "robot", "scene", "initial_state", "control_rate",
                                        "duration", "success", "generalisation", "initial_set", "obligations"};
  EXPECT_EQ(closest_match("duraton", top), "duration");
  EXPECT_EQ(closest_match("Duration", top), "duration");  // case alone
  EXPECT_EQ(closest_match("generalization", top), "generalisation");
  EXPECT_EQ(closest_match("obligation", top), "obligations");
  EXPECT_EQ(closest_match("foo", top), std::nullopt);
  EXPECT_EQ(closest_match("duration", top), std::nullopt);  // known: nothing to suggest
  EXPECT_EQ(closest_match("x", {"y"}), std::nullopt);        // replacing every character is no typo
  EXPECT_EQ(closest_match("x4", {"x1", "x2"}), std::nullopt); // short names: letter case only
  EXPECT_EQ(closest_match("P", {"p", "v"}), "p");
  EXPECT_EQ(closest_match("seeds", {"samples", "seed"}), "seed");
  EXPECT_EQ(closest_match("--inptu", {"--help", "--input", "--output"}), "--input");
  EXPECT_EQ(closest_match(std::string(100, 'a'), {std::string(99, 'a')}), std::nullopt);  // too long to compare
}

TEST(ClosestMatch, TiesGoToTheFirstKnownName) {
  EXPECT_EQ(closest_match("bax", {"bay", "bar", "box"}), "bay");
}

TEST(DidYouMean, FormatsTheSuggestion) {
  EXPECT_EQ(did_you_mean("pole_mas", {"cart_mass", "pole_mass"}), "did you mean \"pole_mass\"?");
  EXPECT_EQ(did_you_mean("zzz", {"cart_mass", "pole_mass"}), "");
  EXPECT_EQ(join_names({"a", "b", "c"}), "a, b, c");
  EXPECT_EQ(join_names({}), "");
}

TEST(TypoThreshold, OneEditPerThreeCharactersBetweenOneAndThree) {
  EXPECT_EQ(typo_threshold(1), 0u);
  EXPECT_EQ(typo_threshold(2), 0u);
  EXPECT_EQ(typo_threshold(3), 1u);
  EXPECT_EQ(typo_threshold(6), 2u);
  EXPECT_EQ(typo_threshold(9), 3u);
  EXPECT_EQ(typo_threshold(40), 3u);
}

}  // namespace
}  // namespace mcv

#pragma once
// "Did you mean": the known name closest to a misspelled one, for every message that reports an unknown name
// (task keys, spec fields, obligation and template names, CLI subcommands and options).

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mcv {

// Optimal-string-alignment (restricted Damerau-Levenshtein) distance: the fewest insertions, deletions,
// substitutions and transpositions of adjacent characters that turn a into b, no substring edited twice.
// Case-sensitive; O(|a| |b|) time and O(|b|) extra space.
std::size_t edit_distance(std::string_view a, std::string_view b);

// The largest edit distance that still reads as a typo of a name of `length` characters: one edit per three
// characters, at least 1 and at most 3 ("duraton" -> "duration", "angle_tolerence" -> "angle_tolerance", but not
// "foo" -> "seed"); 0 for names of one or two characters, which only letter case can turn into another ("x4" is
// no typo of "x1", "P" may be one of "p").
std::size_t typo_threshold(std::size_t length);

// Names longer than this are never compared (the distance is quadratic in the lengths; such names are not typos).
inline constexpr std::size_t kMaxSuggestedLength = 64;

// The entry of `known` closest to `name` (compared case-insensitively) when it is within typo_threshold of the
// longer of the two and differs from `name` in fewer characters than `name` has; the first such entry on ties.
// nullopt when none is close enough, when `name` itself is known, or when it is longer than kMaxSuggestedLength.
std::optional<std::string> closest_match(std::string_view name, const std::vector<std::string>& known);

// "did you mean \"duration\"?" for closest_match, "" when there is none: for messages such as
// `field "duraton" (line 3): unknown key; did you mean "duration"? (known: ...)`.
std::string did_you_mean(std::string_view name, const std::vector<std::string>& known);

// "a, b, c": the known names in a message.
std::string join_names(const std::vector<std::string>& names, std::string_view separator = ", ");

}  // namespace mcv

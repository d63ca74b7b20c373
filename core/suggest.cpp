#include "core/suggest.h"

#include <algorithm>
#include <cctype>
#include <numeric>

namespace mcv {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  // Three rows of the dynamic programme: d(i-2, .), d(i-1, .), d(i, .).
  const std::size_t m = b.size();
  std::vector<std::size_t> before(m + 1), previous(m + 1), current(m + 1);
  std::iota(previous.begin(), previous.end(), std::size_t{0});
  for (std::size_t i = 1; i <= a.size(); ++i) {
    current[0] = i;
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      current[j] = std::min({previous[j] + 1, current[j - 1] + 1, previous[j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        current[j] = std::min(current[j], before[j - 2] + 1);
    }
    std::swap(before, previous);
    std::swap(previous, current);
  }
  return previous[m];
}

std::size_t typo_threshold(std::size_t length) { return length <= 2 ? 0 : std::clamp<std::size_t>(length / 3, 1, 3); }

namespace {
std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}
}  // namespace

std::optional<std::string> closest_match(std::string_view name, const std::vector<std::string>& known) {
  if (name.size() > kMaxSuggestedLength || std::find(known.begin(), known.end(), name) != known.end())
    return std::nullopt;
  const std::string n = lower(name);
  std::optional<std::string> best;
  std::size_t best_distance = 0;
  for (const std::string& k : known) {
    if (k.size() > kMaxSuggestedLength) continue;
    const std::size_t d = edit_distance(n, lower(k));
    if (d > typo_threshold(std::max(n.size(), k.size())) || d >= n.size()) continue;
    if (!best || d < best_distance) {
      best = k;
      best_distance = d;
    }
  }
  return best;
}

std::string did_you_mean(std::string_view name, const std::vector<std::string>& known) {
  const std::optional<std::string> m = closest_match(name, known);
  return m ? "did you mean \"" + *m + "\"?" : std::string();
}

std::string join_names(const std::vector<std::string>& names, std::string_view separator) {
  std::string out;
  for (const std::string& n : names) {
    if (!out.empty()) out += separator;
    out += n;
  }
  return out;
}

}  // namespace mcv

#include "synth/faults.h"

#include <algorithm>
#include <regex>
#include <sstream>

#include "core/error.h"
#include "core/suggest.h"
#include "synth/design.h"
#include "synth/extract.h"

namespace mcv::synth {
namespace {

// The sites are written against the block texts of the builtin designer's balance design (synth/
// builtin_designer.cpp) and of designs in the same idiom; apply_fault refuses a design they do not match.
std::vector<FaultKind> make_kinds() {
  return {
      {"wrong_sign_model", "wrong sign", "task_model",
       "a sign flipped in the task model: gravity negative (a hanging pendulum) or the pole's input gain negated",
       false,
       {{R"(g = 9\.81)", "g = -9.81"}, {R"(\[m \* lc / D\]\])", "[-m * lc / D]]"}}},
      {"swapped_state_order", "swapped state order", "task_converter",
       "two entries of the task state swapped in the task converter (y with theta, or y' with theta')", false,
       {{R"((measured_ee_pose\[4\] - y0), (pole\["positions"\]\[0\]))", "$2, $1"},
        {R"((measured_ee_twist\[4\]),(\s*)(pole\["velocities"\]\[0\]))", "$3,$2$1"}}},
      {"wrench_rotation_for_translation", "rotation/translation swapped", "tracking_converter",
       "the cart force written into the wrench's pitch moment (index 1) instead of its y force (index 4)", false,
       {{R"(w\[4\] = task_u\[0\])", "w[1] = task_u[0]"}}},
      {"pose_rotation_for_translation", "rotation/translation swapped", "task_converter",
       "the cart position read from the pose's pitch (index 1) instead of its y (index 4)", false,
       {{R"(measured_ee_pose\[4\] - y0)", "measured_ee_pose[1] - y0"}}},
      {"degrees_for_radians", "degrees for radians", "task_converter",
       "the pole's angle or rate converted to degrees in the task state", false,
       {{R"(pole\["positions"\]\[0\])", "pole[\"positions\"][0] * 57.29577951308232"},
        {R"(pole\["velocities"\]\[0\])", "pole[\"velocities\"][0] * 57.29577951308232"}}},
      {"forbidden_call", "forbidden call", "tracking_converter",
       "a call outside the design language (print, open) in a converter", false,
       {{R"((def wrench\(task_u\):\n))", "$1    print(task_u)\n"},
        {R"((def target_pose\(controller_parameters\):\n))", "$1    open(\"pose.txt\")\n"}}},
      {"missing_format_tag", "missing format tag", "task_model",
       "one step tag of the strategy answer left out (its block is untagged)", true,
       {{R"((^|\n)<(task_model|tracking_model|task_controller|tracking_controller)>\n)", "$1"}}},
      {"division_by_zero_at_equilibrium", "converter failing at the equilibrium", "task_converter",
       "the pole angle multiplied by |theta| / |theta|: a division by zero at the upright pole", false,
       {{R"(pole\["positions"\]\[0\], )", "pole[\"positions\"][0] * abs(pole[\"positions\"][0]) / "
                                          "abs(pole[\"positions\"][0]), "}}},
      {"slow_converter", "slow converter", "tracking_converter",
       "1e5 loop iterations per call of the wrench converter (within the language's step budget)", false,
       {{R"((def wrench\(task_u\):\n    w = np\.zeros\(6\)\n))",
         "$1    for i in range(100000):\n        w[0] = w[0] * 1.0\n"}}},
      // The rest of the failure taxonomy of LLM control design (issue 12, `mcverify bench --designer faulty`).
      {"missing_model_term", "missing model term", "task_model",
       "a term left out of the task model: gravity dropped, or the force's effect on the pole", false,
       {{R"(g = 9\.81)", "g = 0.0"}, {R"(\[Ip / D\], \[m \* lc / D\]\])", "[Ip / D], [0]]"}}},
      {"wrong_mass", "wrong masses", "task_model",
       "a mass of the task model off by a factor 10 (the pole's, or the cart's own)", false,
       {{R"(m = 0\.01\b)", "m = 0.1"}, {R"(m = 0\.01\b)", "m = 0.001"}, {R"(M = 0\.1 \+)", "M = 1.0 +"}}},
      {"gains_off_by_orders", "gains off by orders of magnitude", "task_controller",
       "the LQR's force weight R scaled by 1e4 (a limp controller) or by 1e-4 (a violent one)", false,
       {{R"(R = np\.array\(\[\[([^\]]*)\]\]\))", "R = np.array([[($1) * 1e4]])"},
        {R"(R = np\.array\(\[\[([^\]]*)\]\]\))", "R = np.array([[($1) * 1e-4]])"}}},
      {"non_positive_definite_weights", "non-positive-definite weights", "task_controller",
       "a negative weight: the first entry of Q, or R, negated", false,
       {{R"(Q = np\.diag\(\[)", "Q = np.diag([-"}, {R"(R = np\.array\(\[\[)", "R = np.array([[-"}}},
      {"wrong_dimensions", "wrong dimensions", "task_model",
       "a matrix of the wrong size: an extra row in B", false,
       {{R"(B = np\.array\(\[\[0\], )", "B = np.array([[0], [0], "}}},
      {"mask_rotation_for_translation", "rotation/translation swapped", "tracking_controller",
       "the force-control mask on the roll axis (index 1) instead of y (index 4)", false,
       {{R"(force_control_axis_mask=\[0, 0, 0, 0, 1, 0\])", "force_control_axis_mask=[0, 1, 0, 0, 0, 0]"}}},
      {"syntax_error", "syntax errors", "tracking_converter",
       "a def without its colon, or an unbalanced bracket", false,
       {{R"(def wrench\(task_u\):)", "def wrench(task_u)"}, {R"(w = np\.zeros\(6\))", "w = np.zeros((6)"}}},
      {"malformed_strategy", "malformed strategy", "task_controller",
       "the LQR controller constructed without R, or with an R of the wrong shape", false,
       {{R"(LQRController\(task_model, Q, R\))", "LQRController(task_model, Q)"},
        {R"(R = np\.array\(\[\[([^\]]*)\]\]\))", "R = np.array([[$1, 0.0]])"}}},
  };
}

std::string block(const std::string& step, const std::string& code) {
  return "<" + step + ">\n```python\n" + code + (code.empty() || code.back() == '\n' ? "" : "\n") + "```\n";
}

}  // namespace

const std::vector<FaultKind>& fault_kinds() {
  static const std::vector<FaultKind> kinds = make_kinds();
  return kinds;
}

const FaultKind& find_fault(const std::string& name) {
  std::vector<std::string> names;
  for (const FaultKind& k : fault_kinds()) {
    if (k.name == name) return k;
    names.push_back(k.name);
  }
  const std::string hint = did_you_mean(name, names);
  throw InputError("unknown fault kind \"" + name + "\"" + (hint.empty() ? "" : "; " + hint) + " (kinds: " +
                   join_names(names) + ")");
}

std::vector<std::string> fault_families() {
  std::vector<std::string> out;
  for (const FaultKind& k : fault_kinds())
    if (std::find(out.begin(), out.end(), k.family) == out.end()) out.push_back(k.family);
  return out;
}

std::string apply_fault(const FaultKind& kind, const std::string& text, std::uint64_t seed) {
  struct Match {
    std::size_t site;
    std::size_t position, length;
  };
  std::vector<Match> matches;
  for (std::size_t i = 0; i < kind.sites.size(); ++i) {
    const std::regex re(kind.sites[i].pattern);
    for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it)
      matches.push_back({i, static_cast<std::size_t>(it->position()), static_cast<std::size_t>(it->length())});
  }
  if (matches.empty())
    throw InputError("fault " + kind.name + ": none of its sites occurs in the " + kind.step +
                     " text, so it cannot be seeded into this design");
  const Match& m = matches[seed % matches.size()];
  const std::string original = text.substr(m.position, m.length);
  const std::string replaced =
      std::regex_replace(original, std::regex(kind.sites[m.site].pattern), kind.sites[m.site].replacement,
                         std::regex_constants::format_first_only);
  const std::string out = text.substr(0, m.position) + replaced + text.substr(m.position + m.length);
  require(out != text, "fault " + kind.name + ": the replacement left the text unchanged");
  return out;
}

std::vector<std::string> steps_asked(const std::string& opening) {
  std::vector<std::string> out;
  std::istringstream in(opening);
  for (std::string line; std::getline(in, line);) {
    if (line.size() < 3 || line.front() != '<' || line.back() != '>') continue;
    const std::string step = line.substr(1, line.size() - 2);
    const auto& names = Design::step_names();
    if (std::find(names.begin(), names.end(), step) != names.end() &&
        std::find(out.begin(), out.end(), step) == out.end())
      out.push_back(step);
  }
  return out;
}

std::string apply_fault_to_answer(const FaultKind& kind, const std::string& answer, std::uint64_t seed,
                                  bool* changed) {
  if (changed) *changed = false;
  std::string out = answer;
  if (kind.answer_level) {
    try {
      out = apply_fault(kind, answer, seed);
    } catch (const InputError&) {
      return answer;
    }
  } else {
    const Extraction ex = extract_blocks(answer, Design::step_names(), false);
    const auto it = ex.blocks.find(kind.step);
    if (it == ex.blocks.end()) return answer;
    const std::size_t at = answer.find(it->second.code);
    if (at == std::string::npos) return answer;
    try {
      out = answer.substr(0, at) + apply_fault(kind, it->second.code, seed) + answer.substr(at + it->second.code.size());
    } catch (const InputError&) {
      return answer;  // the block is written in another idiom: the fault does not apply to it
    }
  }
  if (changed) *changed = out != answer;
  return out;
}

FaultyDesigner::FaultyDesigner(ChatSource& base, const FaultKind& kind, std::uint64_t seed, Mode mode,
                               double repair_probability)
    : base_(base), kind_(kind), seed_(seed), mode_(mode), repair_probability_(repair_probability), rng_(seed) {
  require(repair_probability >= 0.0 && repair_probability <= 1.0,
          "FaultyDesigner: the repair probability must be in [0, 1]");
}

bool FaultyDesigner::repairs_this_round() {
  if (repair_probability_ >= 1.0) return true;
  const double u = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
  return u < repair_probability_;
}

std::string FaultyDesigner::describe() const {
  const std::string mode = mode_ == Mode::kStubborn ? "stubborn"
                           : repair_probability_ >= 1.0
                               ? "repairing"
                               : "repairing with probability " + std::to_string(repair_probability_) + " per round";
  return "faulty: " + base_.describe() + " with the seeded fault " + kind_.name + " (" + kind_.family + ", seed " +
         std::to_string(seed_) + ", " + mode + "; a fault model, not an LLM)";
}

std::string FaultyDesigner::repaired(const std::string& base_answer, const std::vector<std::string>& allowed) {
  const Extraction ex = extract_blocks(base_answer, allowed, false);
  if (ex.blocks.count(kind_.step)) return base_answer;
  std::string out = "From the findings, my <" + kind_.step + "> block was wrong; here it is corrected.\n\n";
  const auto metrics = ex.blocks.find("metrics");
  if (metrics != ex.blocks.end()) out += block("metrics", metrics->second.code);
  return out + block(kind_.step, correct_block_);
}

std::string FaultyDesigner::complete(const std::vector<Message>& messages) {
  const std::string answer = base_.complete(messages);
  if (messages.size() < 2) return answer;
  const std::vector<std::string> allowed = steps_asked(messages[1].content);
  if (allowed.empty()) return answer;
  const bool repairing = mode_ == Mode::kRepairing;
  // A repairing designer sends the fault first; afterwards each turn that allows the step repairs it with the
  // repair probability (decided once per such turn, until it has repaired).
  const bool step_allowed = std::find(allowed.begin(), allowed.end(), kind_.step) != allowed.end();
  const bool repair_now = repairing && faulty_answers_ > 0 &&
                          (repairs_ > 0 || !step_allowed || kind_.answer_level || repairs_this_round());
  if (!repair_now) {
    bool changed = false;
    const std::string faulty = apply_fault_to_answer(kind_, answer, seed_, &changed);
    if (changed) {
      if (correct_block_.empty() && !kind_.answer_level) {
        const Extraction ex = extract_blocks(answer, Design::step_names(), false);
        correct_block_ = ex.blocks.at(kind_.step).code;
      }
      ++faulty_answers_;
      return faulty;
    }
    return answer;
  }
  // Repairing, after the faulty answer: the correct block wherever the dialogue allows the step.
  const bool has_blocks = !extract_blocks(answer, allowed, false).blocks.empty();
  if (kind_.answer_level || !has_blocks || repairs_ > 0 ||
      std::find(allowed.begin(), allowed.end(), kind_.step) == allowed.end())
    return answer;
  ++repairs_;
  return repaired(answer, allowed);
}

}  // namespace mcv::synth

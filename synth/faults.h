#pragma once
// Seeded faults in designs (issue 15; reused by a `faulty` designer for `mcverify bench`, issue 12).
//
// A fault kind is one row of a table: a name, its family (the kinds of mistake designers make: a wrong sign, a
// swapped state order, rotation and translation swapped, degrees for radians, a forbidden call, a missing
// format tag, a converter failing at the equilibrium, a slow converter, a malformed strategy), the step it
// edits, and its sites: regular expressions with their replacement. apply_fault picks one matching site by the
// seed and replaces it; it throws when no site matches, and the result always differs from the input, so each
// fault provably changes the design. Answer-level kinds (the format family) edit the whole answer instead of a
// block.
//
// FaultyDesigner plays another designer's answers (a ChatSource, e.g. the builtin designer) with one fault:
// stubborn, it sends the faulty block every time the step is asked for; repairing, it sends the faulty block
// once and afterwards, in every turn whose dialogue allows the step (the opening's tag list), the correct block.

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "synth/chat.h"

namespace mcv::synth {

struct FaultSite {
  std::string pattern;      // ECMAScript regex over the block (or answer) text
  std::string replacement;  // std::regex_replace format ($1, $2, ...)
};

struct FaultKind {
  std::string name;         // e.g. "wrong_sign_gravity"
  std::string family;       // e.g. "wrong sign"
  std::string step;         // the design step it edits; for answer-level kinds the step whose dialogue it hits
  std::string description;  // one line
  bool answer_level = false;
  std::vector<FaultSite> sites;
};

// The registry, in a fixed order.
const std::vector<FaultKind>& fault_kinds();
// Throws InputError naming the valid kinds.
const FaultKind& find_fault(const std::string& name);
// The distinct families, in registry order.
std::vector<std::string> fault_families();

// `text` with one site of `kind` replaced: the seed picks among all matches of all sites. Throws InputError
// when nothing matches (the fault does not apply to this design).
std::string apply_fault(const FaultKind& kind, const std::string& text, std::uint64_t seed);

// `answer` with the fault applied to the block of kind.step (or, answer-level, to the answer); the answer
// unchanged when it holds no block of that step. `changed` (nullable) tells whether it applied.
std::string apply_fault_to_answer(const FaultKind& kind, const std::string& answer, std::uint64_t seed,
                                  bool* changed = nullptr);

// The step tags an opening asks for: its lines that are exactly "<step>" for a design step.
std::vector<std::string> steps_asked(const std::string& opening);

class FaultyDesigner : public ChatSource {
 public:
  enum class Mode { kStubborn, kRepairing };
  // repair_probability (kRepairing only): the chance that a turn after the faulty answer, in which the dialogue
  // allows the step, brings the correct block (1: the first such turn always does).
  FaultyDesigner(ChatSource& base, const FaultKind& kind, std::uint64_t seed, Mode mode,
                 double repair_probability = 1.0);

  std::string complete(const std::vector<Message>& messages) override;
  std::string name() const override { return "faulty"; }
  std::string describe() const override;

  const FaultKind& kind() const { return kind_; }
  int faulty_answers() const { return faulty_answers_; }  // answers sent with the fault
  int repairs() const { return repairs_; }                // answers that carried the correct block afterwards

 private:
  std::string repaired(const std::string& base_answer, const std::vector<std::string>& allowed);
  bool repairs_this_round();
  ChatSource& base_;
  const FaultKind& kind_;
  std::uint64_t seed_;
  Mode mode_;
  double repair_probability_;
  std::mt19937_64 rng_;
  std::string correct_block_;  // the base's block of kind.step, as first seen
  int faulty_answers_ = 0, repairs_ = 0;
};

}  // namespace mcv::synth

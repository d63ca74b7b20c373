// Fuzzer of the answer block extractor (synth/extract.h): any answer text, with the four steps of the balance
// dialogue (first turn) and with one step (a reflection turn; the single-untagged-block rule). The contract is
// "never throws on any answer text": here any exception at all is a finding.

#include "fuzz/fuzz_util.h"
#include "synth/extract.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::vector<std::string> kSteps = {"task_model", "task_controller", "tracking_model",
                                                  "tracking_controller"};
  static const std::vector<std::string> kOne = {"task_controller"};
  const std::string answer = mcv::fuzz::text_of(data, size);
  // A first turn of the balance dialogue and a reflection turn on one step (two calls: std::regex makes each
  // call cost ~10 us per input byte under the sanitizers).
  const mcv::synth::Extraction a = mcv::synth::extract_blocks(answer, kSteps, true);
  const mcv::synth::Extraction b = mcv::synth::extract_blocks(answer, kOne, false);
  for (const mcv::synth::Extraction* x : {&a, &b}) {
    if (x->ok() != x->complaint().empty()) std::abort();
    for (const auto& [step, block] : x->blocks) {
      if (block.step != step) std::abort();  // a block is filed under the step it was matched to
    }
  }
  return 0;
}

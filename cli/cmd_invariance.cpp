// mcverify invariance --spec spec.json: certify a safety property of a closed loop written as expressions
// (verify/invariance_spec.h).

#include <iostream>
#include <memory>

#include "cli/command.h"
#include "verify/invariance_spec.h"

namespace {

struct InvarianceArgs {
  std::string spec, output;
  int threads = 1;
};

mcv::cli::RunFn setup_invariance(CLI::App& sub) {
  auto a = std::make_shared<InvarianceArgs>();
  sub.add_option("--spec", a->spec, "invariance spec (JSON): states, inputs, dynamics, controller, safety_index, "
                                    "initial_set, unsafe_set, horizon, samples (<= 10^6), confidence (1 - beta, e.g. "
                                    "0.999999) or beta, seed; optional region "
                                    "(default: verify/invariance_spec.h), delta, boundary_fraction, cover")
      ->required();
  sub.add_option("--threads", a->threads, "worker threads (0 = all cores); results do not depend on it")
      ->check(CLI::NonNegativeNumber);
  sub.add_option("--output", a->output, "write the report JSON here (atomically) instead of stdout");
  sub.footer(std::string("Certified: phi <= 0 on the sampled initial set, phi > 0 on the sampled unsafe set, no "
                         "sampled trajectory leaves {phi <= 0} or reaches the unsafe set within the horizon.\n"
                         "Invariance starts from i.i.d. uniform states of {phi <= 0} within the region, drawn "
                         "exactly through an interval cover of that set (the report gives its boxes, volume "
                         "fraction and acceptance rate), and separately from the band {-delta <= phi <= 0}.\n"
                         "Exit 0 certified, 1 refuted, 2 bad spec, 3 inconclusive.\n") +
             mcv::cli::kExitCodesHelp);
  return [a]() -> int {
    const mcv::verify::InvarianceSpec spec = mcv::verify::load_invariance_spec(a->spec);
    const mcv::verify::InvarianceReport report = mcv::verify::run_invariance(spec, a->threads);
    mcv::cli::emit_json(report.to_json(), a->output);
    return mcv::verify::exit_code_of(report.status);
  };
}

}  // namespace

MCV_REGISTER_COMMAND("invariance", "certify a safety index of a closed loop written as expressions (sampled, CVODE)",
                     setup_invariance);

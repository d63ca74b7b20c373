// Fuzzer of `mcverify invariance` specs: the JSON file read as the CLI reads it (load_invariance_spec), then
// what run_invariance builds from a spec before integrating anything: the closed loop (right-hand side,
// controller or step map, Jacobian), phi with its gradient and enclosure, and the sets (a sample of the initial
// set, margins, their JSON).

#include <vector>

#include "core/rng.h"
#include "fuzz/fuzz_util.h"
#include "verify/invariance_spec.h"

namespace {

void exercise(const mcv::verify::InvarianceSpec& spec) {
  using mcv::verify::TimeModel;
  const int n = static_cast<int>(spec.states.size());
  std::vector<double> x(static_cast<std::size_t>(n)), out(static_cast<std::size_t>(n));
  mcv::Rng rng(1);
  spec.initial_set->sample(rng, x.data());
  (void)spec.initial_set->margin(x.data());
  (void)spec.unsafe_set->margin(x.data());
  (void)spec.initial_set->to_json();
  (void)spec.unsafe_set->to_json();
  if (spec.region) (void)spec.region->to_json();

  const mcv::verify::ScalarFunction phi = spec.phi();
  (void)phi.value(x.data());
  std::vector<double> g(static_cast<std::size_t>(n));
  phi.grad(x.data(), g.data());
  if (phi.range) (void)phi.range(x.data(), x.data());

  const std::unique_ptr<mcv::verify::ClosedLoop> loop = spec.closed_loop();
  std::vector<double> u(static_cast<std::size_t>(loop->input_dimension()));
  switch (loop->time_model()) {
    case TimeModel::kDiscrete:
      loop->step(0.0, x.data(), out.data());
      break;
    case TimeModel::kSampledData:
      loop->control(0.0, x.data(), u.data());
      [[fallthrough]];
    default:
      loop->rhs(0.0, x.data(), u.data(), out.data());
      if (loop->has_jacobian()) {
        std::vector<double> J(static_cast<std::size_t>(n * n));
        loop->jacobian(0.0, x.data(), u.data(), J.data());
      }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static mcv::fuzz::InputFile file(".spec.json");
  try {
    const std::string& path = file.write(mcv::fuzz::text_of(data, size));
    const mcv::verify::InvarianceSpec spec = mcv::verify::load_invariance_spec(path);
    exercise(spec);
  } catch (const mcv::Error&) {
  }
  return 0;
}

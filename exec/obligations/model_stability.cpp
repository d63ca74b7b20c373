// model_stability: the task model closed by the LQR task controller's gain, A - B K, has its eigenvalues in the
// open left half plane (unit disk for a discrete design), computed from the design's own model and gain.

#include "exec/obligations/registry.h"

namespace mcv::exec {
namespace {

class ModelStabilityObligation final : public ObligationProcedure {
 public:
  const char* name() const override { return "model_stability"; }
  const char* summary() const override {
    return "eig(A - B K) of the task model under the LQR gain is stable (open left half plane / unit disk)";
  }
  verify::Obligation discharge(CertificationContext& c) const override {
    const LqrProblem p = lqr_problem(c);
    if (!p.lqr) return inconclusive_obligation(name(), "the task controller is not an LQRController");
    return verify::check_model_stability(p.kind, p.A, p.B, p.lqr->K());
  }
};

}  // namespace

const ObligationProcedure& model_stability_obligation() {
  static const ModelStabilityObligation o;
  return o;
}

}  // namespace mcv::exec

// riccati: the LQR task controller's Riccati equation (CARE, or DARE for a discrete design) is solved: the
// solution the controller computed from the design's A, B, Q, R has a relative residual below tolerance, is
// symmetric positive semidefinite and stabilizes the model (verify::check_riccati). The checker compiles the
// design, so A, B, Q, R, X and K are the design's own, recomputed, never read from a certificate.

#include "exec/obligations/registry.h"
#include "verify/linearize.h"

namespace mcv::exec {

LqrProblem lqr_problem(const CertificationContext& c) {
  LqrProblem p;
  p.lqr = dynamic_cast<const controllers::LqrController*>(c.design.system->task_controller());
  if (!p.lqr) return p;
  const controllers::LinearModel& m = p.lqr->model();
  p.A = m.A;
  p.B = m.B;
  if (p.lqr->discrete_period() > 0.0) {
    p.kind = verify::RiccatiKind::kDiscrete;
    verify::zoh_discretization(m.A, m.B, p.lqr->discrete_period(), p.A, p.B);
  }
  return p;
}

verify::Obligation inconclusive_obligation(const std::string& name, const std::string& why) {
  verify::Obligation ob;
  ob.name = name;
  ob.status = verify::ObligationStatus::kInconclusive;
  ob.message = why;
  return ob;
}

namespace {

class RiccatiObligation final : public ObligationProcedure {
 public:
  const char* name() const override { return "riccati"; }
  const char* summary() const override {
    return "the LQR task controller's Riccati equation is solved (relative residual, symmetry, positive "
           "semidefiniteness, stabilizing), on the design's own model, Q and R";
  }
  verify::Obligation discharge(CertificationContext& c) const override {
    const LqrProblem p = lqr_problem(c);
    if (!p.lqr) return inconclusive_obligation(name(), "the task controller is not an LQRController");
    const Eigen::MatrixXd S = Eigen::MatrixXd::Zero(p.A.rows(), p.B.cols());
    return verify::check_riccati(p.kind, p.A, p.B, p.lqr->Q(), p.lqr->R(), S, p.lqr->riccati());
  }
};

}  // namespace

const ObligationProcedure& riccati_obligation() {
  static const RiccatiObligation o;
  return o;
}

}  // namespace mcv::exec

#pragma once
// The builtin designer: the offline default of `mcverify synthesize`. A rule-based control expert behind the
// same ChatSource interface as an LLM, answering the same three dialogues in the same block format (tags and
// fenced blocks, prose around them), so that extraction, reflection, verification and reports are exercised
// exactly as with an LLM. It reads the conversation, not the pipeline's internals: which dialogue (the opening's
// "Dialogue k of 3" heading), which turn (opening, reflection, summary: the prompts' fixed first lines) and, in
// the parameter dialogue, the success checks and the verifier's findings shown to it.
//
// It is given nothing else: no task file, no plant (issue 15); whatever it uses reaches every designer in the
// prompts (scene attributes, success criterion, template query values such as arm_inertia_along([0, 1, 0])).
// Its expertise, for a task with a cart-pole in the scene (tasks/balance.yaml):
//   strategy    task state z = [y, theta, y', theta'] (cart position along world y from its start, PolePin angle,
//               positive tilting the tip towards -y, and their rates); task control: the force on the cart along
//               world y. The model is the cart-pole linearized about the upright pole, from Lagrange's equations
//               with the pole's inertia about the pin (point mass at the tip, or a uniform rod), where the cart's
//               mass M is the cart's own plus the arm's operational-space inertia along world y at the start pose
//               (the template query arm_inertia_along([0, 1, 0]) in the task model block: the cart is welded to
//               the arm, so the arm's inertia is part of what a force on the cart accelerates). LQRController with
//               Bryson-rule weights from the task's tolerances; the arm-with-objects model and a
//               PoseForceController with force control along world y only, holding the other five axes.
//   data flow   converters from measured_ee_pose / measured_ee_twist and PolePin's joint state; the start pose
//               (controller_parameters["initial_ee_pose"]) as the pose target; the LQR force as the wrench's y.
//   parameters  metrics (pole angle, cart displacement, cart force); retuning from the success checks and the
//               verifier's findings: cart travel or final offset too large -> heavier y weights; pole not settled
//               -> heavier angle weight; end-effector pose disturbed, torques saturated, a refuted plant
//               stability or a diverged run -> a heavier force weight R (gentler pushes). Weights change by a
//               factor 4 per round; when everything holds it keeps the design and names the metrics only.
// For any other scene it holds the start pose (no skill-specific rule) and says so in its answers.
//
// Prompt modes (read from the system message's "Prompt mode: X" line): in `template` mode (no task level) it
// computes the LQR gain offline on the same model and writes the law u = -K z into the tracking converter's
// wrench function of the PoseForceController; in `api` and `hierarchy` modes (no templates, no robot model) it
// has no rule that balances the pole without gravity compensation and writes a joint PD that holds the start
// configuration, saying so: the verifier then refutes the design, which is what the ablation measures.

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "models/plant.h"
#include "synth/chat.h"

namespace mcv::synth {

class BuiltinDesigner : public ChatSource {
 public:
  // Answers from the conversation alone (issue 15): the scene's attributes, the initial state, the success
  // criterion and the template queries' values are read from each dialogue's opening (synth::task_in_words);
  // `prompts_dir` only tells it the fixed first lines of the prompts it must recognise.
  explicit BuiltinDesigner(std::string prompts_dir = "");

  std::string complete(const std::vector<Message>& messages) override;
  std::string name() const override { return "builtin"; }
  std::string describe() const override;

  // LQR weights the designer currently proposes: diag(Q) of [y, theta, y', theta'] and R.
  struct Weights {
    double q[4] = {0, 0, 0, 0};
    double r = 1.0;
  };
  const Weights& weights() const { return weights_; }
  // The cart mass plus the arm's inertia along y, as read from the opening (0 before any).
  double effective_cart_mass() const { return effective_cart_mass_; }

 private:
  std::string strategy_answer() const;
  std::string data_flow_answer() const;
  std::string parameters_answer(const std::string& evidence);
  std::string summary_answer(int dialogue) const;
  std::string controller_block() const;
  std::string wrench_converter() const;  // template mode: the LQR law in the converter
  std::string joint_pd_converter() const;  // api / hierarchy modes
  void cart_pole_model(Eigen::MatrixXd& A, Eigen::MatrixXd& B) const;
  void read_task(const std::string& opening);

  std::string prompts_dir_;
  bool balance_ = false, initialised_ = false;
  models::CartPoleSpec cart_pole_;
  std::string pole_joint_ = "PolePin";
  double effective_cart_mass_ = 0.0, arm_inertia_ = 0.0;
  Weights weights_;
  int parameter_turns_ = 0;
  std::string mode_ = "full";
};

}  // namespace mcv::synth

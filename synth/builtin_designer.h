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
// The open door and safe pick and place: builtin_door.cpp, builtin_pick_place.cpp (full mode).
// For any other scene it holds the start pose (no skill-specific rule) and says so in its answers.
//
// Prompt modes (read from the system message's "Prompt mode: X" line): in `template` mode (no task level) it
// computes the LQR gain offline on the same model and writes the law u = -K z into the tracking converter's
// wrench function of the PoseForceController. In `api` and `hierarchy` modes (no templates, no robot model in
// the code; the tracking converter's tau(...) computes the joint torques) it writes a joint-space balancing law
// from what the data-flow opening shows (JointLaw below):
//   kinematics  the start pose's body frames and the knowledge that the Gen3's (or Panda's) joint i turns about
//               the z axis of its child link, in chain order: the start Jacobian J, and the chain's product-of-
//               exponentials kinematics; from them the least-norm joint direction d = J^+ e_y that moves the end
//               effector along world y alone (weighted by the joints' velocity limits when the opening states
//               them, d = W^-1 J' (J W^-1 J')^-1 e_y with W^-1 = diag(limit^2): the slow wrist joints move less), and the path's bend a (q(s) = q0 + d s + a s^2 keeps the end
//               effector on its line, by Newton steps on the kinematics);
//   hold        a joint PD about q0 + a y^2, stiff (1000 N m/rad on the shoulder and elbow joints, 100 on the
//               wrist) in every direction but d, so that it does not resist the cart's motion; damping low enough
//               for the 1 kHz sampling (10 and 0.3 N m s/rad; halved when plant_stability finds the sampled-data
//               loop alone unstable);
//   balance     the cart-pole LQR force (cart mass: the cart plus arm_inertia_along([0, 1, 0]), a lower bound of
//               the arm's inertia along d) as the joint torques c F, c the Jacobian's y row;
//   gravity     no model: the first parameter answer adds the joint offsets to the metrics, the next ones take
//               the torque the law applied at the end of the last run (at rest) as the constant gravity torque g
//               of the next design (integral action across rounds).
// In `api` mode the task state comes from the joints (y = c . (q - q0)); in `hierarchy` mode the code has two
// levels: the task state and the cart force from the end-effector pose and twist, then the joint torques.
// Measured (`mcverify synthesize --mode api|hierarchy --certify`): the design after the gravity is learned is
// certified and succeeds on tests/bench/data/balance_quick.yaml and tasks/balance.yaml.

#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "models/plant.h"
#include "synth/chat.h"
#include "synth/start_chain.h"

namespace mcv::synth {

// The arm joints' velocity limits as an opening states them for a task whose kind brings actuator_limits
// ("... within its velocity limit (Actuator1 1.3963, ... rad/s) ...", synthesize.cpp): name and rad/s in the
// stated order; empty when the opening states none.
std::vector<std::pair<std::string, double>> stated_velocity_limits(const std::string& opening);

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
  // The door design's path duration (s) and its plan's peak joint-speed usage (0 before a door was read).
  double door_open_time() const { return door_.open_time; }
  double door_planned_usage() const { return door_.planned_usage; }
  // The planned peak |qdot_i| / velocity limit_i the first door design is timed for (default 0.5; a larger
  // value gives a faster, bolder first design, as a test of the parameter rounds' actuator_limits rule needs).
  void set_door_speed_budget(double budget) { door_.speed_budget = budget; }

 private:
  std::string strategy_answer() const;
  std::string data_flow_answer() const;
  std::string parameters_answer(const std::string& evidence);
  std::string joint_law_parameters_answer(const std::string& evidence, const std::vector<std::string>& failed);
  std::string summary_answer(int dialogue) const;
  std::string controller_block() const;
  std::string wrench_converter() const;  // template mode: the LQR law in the converter
  std::string joint_pd_converter() const;  // api / hierarchy modes without a known arm chain
  std::string joint_law_converter() const;  // api / hierarchy modes
  std::string joint_law_metrics() const;
  std::vector<std::string> learn_gravity(const std::string& evidence);
  Eigen::RowVector4d lqr_gain() const;
  void cart_pole_model(Eigen::MatrixXd& A, Eigen::MatrixXd& B) const;
  void read_task(const std::string& opening);
  void read_arm(const std::string& opening);
  // The door (builtin_door.cpp): read from the opening's scene and criterion lines, planned on chain_.
  void read_door(const std::string& opening);
  void plan_door();
  std::string door_strategy_answer() const;
  std::string door_data_flow_answer() const;
  std::string door_parameters_answer(const std::string& evidence, const std::vector<std::string>& failed);
  std::string door_summary(int dialogue) const;
  std::string door_task_controller_block() const;
  std::string door_tracking_controller_block() const;
  std::string door_metrics() const;
  std::string door_tracking_converter() const;
  // Wiping (builtin_wipe.cpp): read from the opening's board and criterion lines.
  void read_wipe(const std::string& opening);
  std::string wipe_strategy_answer() const;
  std::string wipe_data_flow_answer() const;
  std::string wipe_parameters_answer(const std::vector<std::string>& failed) const;
  std::string wipe_summary(int dialogue) const;
  std::string wipe_task_controller_block() const;
  std::string wipe_tracking_controller_block() const;
  std::string wipe_metrics() const;

  // The api/hierarchy modes' joint-space balancing law (see the top of this file), all from the conversation.
  struct JointLaw {
    bool ok = false;
    Eigen::VectorXd q0;     // start configuration (controller_parameters["initial_arm_position"])
    Eigen::MatrixXd J;      // 6 x n start Jacobian, rotation first, from the body poses
    Eigen::VectorXd d;      // joint direction of a unit end-effector displacement along world y only
    Eigen::VectorXd metric; // W^-1 of d's least norm: the stated velocity limits squared (empty: identity)
    Eigen::VectorXd c;      // the Jacobian's y row: dy = c . dq
    Eigen::VectorXd a;      // the path's bend: q(s) = q0 + d s + a s^2 keeps the end effector on the y line
    Eigen::MatrixXd S, D;   // joint stiffness and damping, zero along d
    Eigen::VectorXd kd;     // the joint damping gains D is made from
    Eigen::VectorXd g;      // gravity torque learned from the last run (zero at first)
    int gravity_updates = 0;
  };

  // The open-door design (see builtin_door.cpp): what the opening says of the door, and the plan.
  struct DoorPlan {
    bool seen = false;       // the opening describes a door and its criterion
    bool planned = false;    // plan_door() ran on a known arm chain
    std::string hinge_joint = "DoorHinge";
    Eigen::Vector3d handle = Eigen::Vector3d::Zero();  // m, world
    double r_lower = 0.0, r_upper = 0.0;               // m, the stated radius range
    double min_angle_deg = 80.0, max_grasp_force = 80.0, duration = 8.0;
    std::vector<std::pair<std::string, Eigen::Vector2d>> limits;  // joint name -> [lower, upper] rad
    Eigen::VectorXd start_pose;                        // measured_ee_pose at the start
    double goal_margin_deg = 4.0;   // the door angle aimed at beyond min_angle_deg on the largest radius
    double arc_deg = 0.0;           // the arc's turn about the estimated hinge
    double translational_stiffness = 300.0;  // N/m
    double damping_ratio = 2.0 / 3.0;        // translational damping / stiffness, s
    std::vector<std::pair<std::string, double>> velocity_limits;  // joint name -> rad/s (the prompt's list)
    double speed_budget = 0.4;       // the planned peak |qdot_i| / velocity limit_i the path is timed for
    double open_time = 0.0;          // s, the arc's duration (from the plan and the budget)
    Eigen::VectorXd knot_times;      // s after the start, when the path reaches each posture row
    double planned_usage = 0.0;      // the plan's peak joint-speed usage at open_time
    std::vector<Eigen::VectorXd> postures;   // null-space posture at progress k / (n - 1)
    int reached_rows = 0;                    // rows the chain reaches; the rest repeat the last
    double worst_limit_margin = 0.0;         // rad, of the planned postures
    int parameter_rounds = 0;
  };
  struct WipePlan {
    bool seen = false;  // the opening describes a wiping board and its criterion
    double board_height = 0.0, y_start = 0.0, y_end = 0.0, eraser_offset = 0.0;  // m
    double force = 0.0;      // N, F of the desired wrench
    double duration = 0.0;   // s, the run
    double path_time = 0.0;  // s, the sweep
    Eigen::VectorXd start_pose;  // measured_ee_pose at the start
  };
  // Door planning helpers (builtin_door.cpp).
  Eigen::VectorXd door_velocity_weights() const;
  void time_door_path();
  std::string door_slower(const std::string& evidence);

  // The pick-and-place design (builtin_pick_place.cpp): what the opening says of the scene and the criterion, and
  // the answers in full mode (null: the opening describes no pick and place).
  struct PickPlacePlan;
  std::shared_ptr<PickPlacePlan> pick_place_;
  void read_pick_place(const std::string& opening);
  std::string pick_place_answer(int dialogue, const std::string& last, bool summary);

  std::string prompts_dir_;
  StartChain chain_;
  DoorPlan door_;
  WipePlan wipe_;
  bool balance_ = false, initialised_ = false;
  models::CartPoleSpec cart_pole_;
  std::string pole_joint_ = "PolePin";
  double effective_cart_mass_ = 0.0, arm_inertia_ = 0.0;
  Weights weights_;
  int parameter_turns_ = 0;
  std::string mode_ = "full";
  JointLaw joint_;
};

}  // namespace mcv::synth

#include "synth/synthesize.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "controllers/template.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/format.h"
#include "core/hash.h"
#include "core/version.h"
#include "exec/success.h"
#include "exec/task_run.h"
#include "models/urdf_loader.h"
#include "synth/extract.h"
#include "synth/prompt.h"
#include "synth/report_facts.h"
#include "synth/transcript.h"

namespace mcv::synth {
namespace {

// Four digits: what a designer reads in prompts.
std::string fmt(double v) { return format_number(v, 4); }
std::string fmt_vector(const Eigen::VectorXd& x) { return format_vector(x, 4); }

std::string join(const std::vector<std::string>& v, const std::string& sep = ", ") {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

// The steps each dialogue asks for, per mode, and the blocks a mode fixes.
struct ModePlan {
  std::vector<std::string> strategy, data_flow, parameters;
  std::map<std::string, std::string> fixed;  // step -> text set before the first dialogue
};

ModePlan plan_of(PromptMode mode) {
  ModePlan p;
  switch (mode) {
    case PromptMode::kFull:
      p.strategy = {"task_model", "tracking_model", "task_controller", "tracking_controller"};
      p.data_flow = {"task_converter", "tracking_converter"};
      // The parameter level may rewrite any block, converters included (issue 15).
      p.parameters = {"metrics", "task_model", "tracking_model", "task_controller", "tracking_controller",
                      "task_converter", "tracking_converter"};
      break;
    case PromptMode::kTemplate:
      p.strategy = {"tracking_model", "tracking_controller"};
      p.data_flow = {"tracking_converter"};
      p.parameters = {"metrics", "tracking_model", "tracking_controller", "tracking_converter"};
      p.fixed = {{"task_model", "task_model = setup_placeholder_model()\n"}, {"task_controller", "task_controller = None\n"}};
      break;
    case PromptMode::kHierarchy:  // the same steps as api; the mode text asks for two levels in the code
    case PromptMode::kApi:
      p.strategy = {};  // nothing to choose: the controller is fixed
      p.data_flow = {"tracking_converter"};
      p.parameters = {"metrics", "tracking_converter"};
      p.fixed = {{"task_model", "task_model = setup_placeholder_model()\n"},
                 {"tracking_model", "tracking_model = setup_arm_model(arm_type)\n"},
                 {"task_controller", "task_controller = None\n"},
                 {"tracking_controller", "tracking_controller = IdentityController(tracking_model)\n"}};
      break;
  }
  return p;
}


// Applies the extracted blocks to a copy of `draft` (issue 15). An answer that holds every step of its dialogue
// is complete and replaces whole blocks. A partial answer replaces only the blocks it gives; in a converter step
// it merges function by function, but only into a block the designer wrote (`written`): a block still holding
// the blank design's functions is replaced whole, so that no function the designer never wrote survives.
// Throws LangError/InputError from replace_functions.
Design apply_blocks(const Design& draft, const Extraction& ex, const std::vector<std::string>& dialogue_steps,
                    const std::set<std::string>& written) {
  const bool complete = std::all_of(dialogue_steps.begin(), dialogue_steps.end(),
                                    [&](const std::string& st) { return ex.blocks.count(st) > 0; });
  Design d = draft;
  for (const std::string& step : Design::step_names()) {
    const auto it = ex.blocks.find(step);
    if (it == ex.blocks.end()) continue;
    if (!complete && Design::is_function_step(step) && written.count(step))
      d.replace_functions(step, it->second.code);
    else
      d.replace_step(step, it->second.code);
  }
  return d;
}

// The steps whose text differs between two designs, in canonical order.
std::vector<std::string> changed_steps(const Design& before, const Design& after) {
  std::vector<std::string> out;
  for (const std::string& step : Design::step_names())
    if (before.text(step) != after.text(step)) out.push_back(step);
  return out;
}

struct Feedback {
  bool accepted = false;
  bool compiled = false;        // the candidate compiled (a later failure is the design's run-time failure)
  std::string errors;           // what failed (parse, compile, verification verdict, success checks)
  std::string counterexamples;  // verifier findings
  std::string metrics;          // time series text
  // The findings in short ("name status: text"), what a repair-round record lists as sent before the next
  // answer; empty: the first line of `errors` stands for them. `verdict`: the toolkit's conclusion in one line.
  std::vector<std::string> findings;
  std::string verdict;
};

struct DialogueText {
  std::string name;
  std::string opening;  // rendered
  std::vector<std::string> steps;
  // The first answer must hold every step and replaces whole blocks (the parameter dialogue: any of the steps,
  // merged function by function like every later fix).
  bool require_all_first = true;
  // What the opening already reported against the current design (the parameter dialogue's evidence when it
  // is not accepted): recorded first among the problems, so the report shows what the first answer answered.
  std::string opening_findings;
  std::vector<std::string> opening_findings_list;  // the same in short, for the repair-round records
  std::function<std::string(const Feedback&, const Design&)> reflection;  // rendered reflection prompt
  std::function<std::string(const Design&)> summary;                      // rendered summary prompt
};

void add_cost(reports::DesignerCost& cost, const ChatUsage& used, double seconds) {
  ++cost.requests;
  cost.seconds += seconds;
  cost.tokens_reported = cost.tokens_reported || used.reports > 0;
  cost.reasoning_reported = cost.reasoning_reported || used.reasoning_reports > 0;
  cost.prompt_tokens += used.prompt_tokens;
  cost.completion_tokens += used.completion_tokens;
  cost.reasoning_tokens += used.reasoning_tokens;
}

// The first line of `text`, cut to `max` characters.
std::string first_line(const std::string& text, std::size_t max = 160) {
  std::string line = text.substr(0, text.find('\n'));
  if (line.size() > max) line = line.substr(0, max - 3) + "...";
  return line;
}

// The findings an answer's feedback sends to the designer, in short.
std::vector<std::string> findings_sent_by(const Feedback& fb) {
  if (!fb.findings.empty() || fb.accepted) return fb.findings;
  return {"error: " + first_line(fb.errors)};
}

// Writes a repair round into the transcript (synth/transcript.h documents the record).
void record_round(TranscriptWriter* transcript, const std::string& dialogue, const reports::RepairRound& r) {
  if (!transcript) return;
  transcript->append_record(Json{{kRepairRoundRecord,
                                  {{"dialogue", dialogue},
                                   {"round", r.round},
                                   {"findings_sent", r.findings_sent},
                                   {"steps_changed", r.steps_changed},
                                   {"changed_from_accepted", r.changed_from_accepted},
                                   {"verdict", r.verdict}}}});
}

// One dialogue: opening, answers checked by `evaluate`, reflections, summary. Returns the record; `design`
// becomes the last accepted design. The designer works on a draft: each answer that parses is applied to the
// draft (accepted or not), so a fix edits the designer's own last answer, never the blank design. A step of the
// dialogue the designer has not written yet (`written`: the steps the designer wrote so far, in any dialogue) is
// asked for again by name, with the dialogue's first complaint repeated (issue 15). Each problem fed back starts
// with the steps that answer changed. `accepted` tells whether any answer was accepted; without an accepted
// answer and with `summary_when_rejected` false, no summary is asked for (nothing follows the dialogue).
reports::DialogueRecord run_dialogue(ChatSource& source, const std::string& system, const DialogueText& text,
                                     int max_answers, Design& design, std::set<std::string>& written,
                                     const std::function<Feedback(const Design&)>& evaluate,
                                     const std::function<void(const std::string&)>& progress, bool& accepted,
                                     bool summary_when_rejected, TranscriptWriter* transcript) {
  reports::DialogueRecord rec;
  rec.name = text.name;
  accepted = false;
  // Every answer (and the summary) with its wall time and the tokens the source reports for it.
  const auto ask = [&](const std::vector<Message>& conversation) {
    const ChatUsage before = source.usage();
    const auto t0 = std::chrono::steady_clock::now();
    std::string answer = source.complete(conversation);
    add_cost(rec.cost, source.usage() - before,
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    return answer;
  };
  std::vector<Message> messages = {{"system", system}, {"user", text.opening}};
  if (!text.opening_findings.empty()) rec.problems.push_back("Findings sent with the opening:\n" + text.opening_findings);
  Design draft = design;
  std::set<std::string> draft_written = written;
  std::string first_complaint;
  std::vector<std::string> sent = text.opening_findings_list;  // what the next answer replies to
  for (int round = 1; round <= max_answers; ++round) {
    if (progress) progress(text.name + ": answer " + std::to_string(round));
    check_interrupted(text.name + " dialogue (before answer " + std::to_string(round) + ")");
    const std::string answer = ask(messages);
    messages.push_back({"assistant", answer});
    rec.rounds = round;
    const Extraction ex = extract_blocks(answer, text.steps, round == 1 && text.require_all_first);
    Feedback fb;
    std::vector<std::string> changed, changed_from_accepted;
    if (!ex.ok()) {
      fb.errors = ex.complaint();
    } else {
      try {
        const Design candidate = apply_blocks(draft, ex, text.steps, draft_written);
        changed = changed_steps(draft, candidate);
        changed_from_accepted = changed_steps(design, candidate);
        draft = candidate;
        for (const auto& [step, block] : ex.blocks) draft_written.insert(step);
        std::vector<std::string> missing;
        if (text.require_all_first)
          for (const std::string& st : text.steps)
            if (!draft_written.count(st)) missing.push_back("<" + st + ">");
        if (!missing.empty()) {
          fb.errors = "Still missing: " + join(missing) +
                      " (never given in an accepted form in this dialogue): write each, under its tag, with the "
                      "whole step." +
                      (first_complaint.empty() ? "\n" : " The first complaint of this dialogue was:\n" + first_complaint);
        } else {
          fb = evaluate(candidate);
        }
        if (fb.accepted) {
          design = candidate;
          written = draft_written;
          accepted = true;
          for (const auto& [step, block] : ex.blocks) rec.accepted_steps.push_back(step);
        }
      } catch (const Error& e) {
        fb.errors = e.what();
      }
    }
    reports::RepairRound rr;
    rr.round = round;
    rr.findings_sent = sent;
    rr.steps_changed = changed;
    rr.changed_from_accepted = changed_from_accepted;
    rr.verdict = fb.accepted ? (fb.verdict.empty() ? "accepted" : fb.verdict)
                             : (fb.verdict.empty() ? "rejected: " + first_line(fb.errors) : fb.verdict);
    record_round(transcript, text.name, rr);
    rec.repair_rounds.push_back(std::move(rr));
    sent = findings_sent_by(fb);
    if (fb.accepted) break;
    if (first_complaint.empty()) first_complaint = fb.errors;
    const std::string header = "Answer " + std::to_string(round) + " changed " +
                               (changed.empty() ? std::string("no step") : "the steps " + join(changed)) + ".\n";
    fb.errors = header + fb.errors;
    rec.problems.push_back(fb.errors + (fb.counterexamples.empty() ? "" : "\n" + fb.counterexamples));
    if (round == max_answers) break;
    messages.push_back({"user", text.reflection(fb, draft)});
  }
  std::sort(rec.accepted_steps.begin(), rec.accepted_steps.end());
  rec.accepted_steps.erase(std::unique(rec.accepted_steps.begin(), rec.accepted_steps.end()), rec.accepted_steps.end());
  if (!accepted && !summary_when_rejected) return rec;
  messages.push_back({"user", text.summary(design)});
  if (progress) progress(text.name + ": summary");
  check_interrupted(text.name + " dialogue (before its summary)");
  rec.summary = ask(messages);
  return rec;
}

// A check for run_dialogue: the answer is accepted when `check` does not throw; its message is the feedback.
std::function<Feedback(const Design&)> accepted_unless_throws(std::function<void(const Design&)> check) {
  return [check = std::move(check)](const Design& d) {
    Feedback fb;
    try {
      check(d);
      fb.accepted = true;
    } catch (const Error& e) {
      fb.errors = e.what();
    }
    return fb;
  };
}

std::string ports_text(const StrategySummary& s) {
  std::ostringstream o;
  auto ports = [&](const std::vector<StrategySummary::Port>& v) {
    std::string t;
    for (const auto& p : v)
      t += (t.empty() ? "" : ", ") + p.name + " (" + std::to_string(p.size) + (p.optional ? ", optional" : "") + ")";
    return t.empty() ? std::string("none") : t;
  };
  if (s.task_controller_template.empty()) {
    o << "task_controller: None (no task converter functions)\n";
  } else {
    o << "task_controller " << s.task_controller_template << ": input ports " << ports(s.task_inputs)
      << "; output ports " << ports(s.task_outputs) << " (available to the tracking converter as";
    for (const auto& p : s.task_outputs) o << " task_" << p.name;
    o << ")\n";
  }
  o << "tracking_controller " << s.tracking_controller_template << ": input ports " << ports(s.tracking_inputs)
    << "\n";
  return o.str();
}

Evaluation evaluate_design(const CompiledDesign& compiled, const exec::TaskSpec& task, const CompileContext& context,
                           const SynthesisOptions& options) {
  Evaluation e;
  if (options.certify) {
    CertifyOptions co = options.certify_options;
    co.stream = exec::SampleStream::kDialogue;  // the designer sees these samples: never the certificate's
    co.obligation_budget = options.obligation_budget;
    if (options.progress && !co.progress)
      co.progress = [&](const std::string& what) { options.progress("certifying: " + what); };
    e.certification = certify_design(compiled, task, context, co);
  }
  if (e.certification.too_slow)
    for (const verify::Obligation& o : e.certification.obligations)
      if (o.status == verify::ObligationStatus::kInconclusive)  // the first one the budget cut off
        throw NumericalError("no simulation rollout: the design is too slow to check (" + o.name + ": " + o.message +
                             ")");
  if (options.progress) options.progress("simulation rollout");
  {
    const ScopedDeadline budget(options.obligation_budget);
    try {
      e.rollout = exec::run_task(*compiled.system, task);
    } catch (const BudgetExhausted& b) {
      if (!budget.expired()) throw;
      throw NumericalError("the simulation rollout from the task's initial state did not finish within its budget of " +
                           fmt(budget.seconds()) + " s (" + b.what() + "): the design is too slow to check");
    } catch (const Error& x) {
      throw NumericalError(std::string("the simulation rollout from the task's initial state stopped: ") + x.what());
    }
  }
  e.success = exec::evaluate_task(e.rollout, task);
  e.metrics_text = evaluation_text(e.rollout, e.success, compiled, task, options.metric_interval);
  return e;
}

int exit_code_for(verify::ObligationStatus s) { return verify::exit_code_of(s); }

}  // namespace

namespace {

// The door as a designer may know it: the handle, the hinge's line and the radius only as the stated range (the
// scene's true radius is never shown), the hinge's force model and the grasp.
std::string door_in_words(const models::DoorSpec& d) {
  std::ostringstream o;
  const models::HingeModel& h = d.hinge;
  o << "\nScene: a door on a vertical hinge \"DoorHinge\" (0 = closed, positive = opening anticlockwise seen from "
       "above): the handle at (" << fmt(d.handle_x) << ", " << fmt(d.handle_y) << ") m at height "
    << fmt(d.handle_height) << " m, the hinge at (" << fmt(d.handle_x) << ", " << fmt(d.handle_y)
    << " - r) with the radius r only known to lie in [" << fmt(d.radius_lower) << ", " << fmt(d.radius_upper)
    << "] m; the hinge resists with a catch of " << fmt(h.catch_torque) << " N m up to " << fmt(h.catch_angle)
    << " rad, a closing spring of " << fmt(h.spring_stiffness) << " N m/rad about " << fmt(h.spring_rest_angle)
    << " rad, dry friction of " << fmt(h.dynamic_friction) << " N m (" << fmt(h.dynamic_friction + h.static_friction)
    << " N m at breakaway) and viscous friction of " << fmt(h.viscous_friction) << " N m s/rad.\n";
  if (d.grasped)
    o << "Scene: the grasp: the fingers hold the handle " << fmt(d.grasp_offset) << " m ahead of the end-effector "
         "frame along its z axis through a bushing of " << fmt(d.grasp_translational_stiffness) << " N/m and "
      << fmt(d.grasp_rotational_stiffness) << " N m/rad (damping " << fmt(d.grasp_translational_damping)
      << " N s/m, " << fmt(d.grasp_rotational_damping) << " N m s/rad); wrench sensor \"Grasp\" (in "
         "measured_ee_wrench).\n";
  return o.str();
}

// The open_door criterion, with the arm's joint position and effort limits it refers to.
std::string open_door_criterion_in_words(const exec::TaskSpec& task) {
  const exec::OpenDoorCriterion& c = task.open_door;
  const models::Plant plant(task.plant_spec());
  std::ostringstream o;
  o << "Success criterion (open_door): " << c.hinge_joint << " at least " << fmt(c.min_angle * 180.0 / M_PI)
    << " deg within the " << fmt(task.duration) << " s run; peak grasp force (sensor \"" << c.grasp_sensor
    << "\") at most " << fmt(c.max_grasp_force) << " N; peak |tau_i| at most " << fmt(c.torque_limit_fraction)
    << " x the effort limits " << fmt_vector(plant.effort_limits()) << " N m, and no control tick may clip a "
       "torque at its limit; every arm joint with position limits "
       "stays more than " << fmt(c.joint_limit_margin) << " rad inside them (";
  bool first = true;
  for (int i = 0; i < plant.n_arm(); ++i) {
    const models::JointInfo& j = plant.joints()[i];
    if (!std::isfinite(j.lower) || !std::isfinite(j.upper)) continue;
    o << (first ? "" : ", ") << j.name << " [" << fmt(j.lower) << ", " << fmt(j.upper) << "] rad";
    first = false;
  }
  o << (first ? "none" : "") << "; the others are continuous).\n";
  return o.str();
}

// The wiping board as a designer may know it (the contact's parameters included) and the wipe criterion.
std::string wipe_in_words(const models::WipeSpec& w) {
  std::ostringstream o;
  o << "\nScene: a wiping board, its top face at height " << fmt(w.board_height) << " m, " << fmt(w.board_length)
    << " m along x by " << fmt(w.board_width) << " m along y centred at (" << fmt(w.board_x) << ", " << fmt(w.board_y)
    << "); a strip of marks " << fmt(w.marks_width) << " m wide from (" << fmt(w.marks_x) << ", "
    << fmt(w.marks_y_start) << ") to (" << fmt(w.marks_x) << ", " << fmt(w.marks_y_end) << "); the eraser's tip "
    << fmt(w.eraser_offset) << " m ahead of the end-effector frame along its z axis, erasing within "
    << fmt(w.eraser_radius) << " m of the tip at a normal force of at least " << fmt(w.erase_force)
    << " N; contact stiffness " << fmt(w.contact.stiffness) << " N/m, damping " << fmt(w.contact.damping)
    << " N s/m, friction coefficient " << fmt(w.contact.friction) << "; wrench sensor \"Contact\" (in "
       "measured_ee_wrench).\n";
  return o.str();
}

std::string wipe_criterion_in_words(const exec::TaskSpec& task) {
  const exec::WipeCriterion& c = task.wipe;
  std::ostringstream o;
  o << "Success criterion (wipe): the desired wrench [0, 0, 0, 0, 0, -" << fmt(c.desired_force)
    << "] N; at least " << fmt(c.min_erased_fraction) << " of the mark cells erased within the "
    << fmt(task.duration) << " s run; the normal force (sensor \"" << c.contact_sensor << "\") within ["
    << fmt(c.band_low * c.desired_force) << ", " << fmt(c.band_high * c.desired_force) << "] N over at least "
    << fmt(c.min_band_fraction) << " of the wiping path after first contact; peak normal force at most "
    << fmt(c.max_force) << " N; no control tick may clip a torque at its limit.\n";
  return o.str();
}

// What the obligations the task's kind brings (exec::SuccessKind::obligations) ask of every run, so that any
// designer knows the bounds it is certified against.
std::string kind_obligations_in_words(const exec::TaskSpec& task) {
  const exec::SuccessKind* kind = exec::find_success_kind(task.success_kind);
  if (!kind || std::find(kind->obligations.begin(), kind->obligations.end(), "actuator_limits") ==
                   kind->obligations.end())
    return "";
  const models::Plant plant(task.plant_spec());
  std::ostringstream o;
  o << "Certified as well (actuator_limits): in every sampled run each arm joint's speed stays within its velocity "
       "limit (";
  for (int i = 0; i < plant.n_arm(); ++i)
    o << (i ? ", " : "") << plant.joints()[i].name << " " << fmt(plant.joints()[i].velocity_limit);
  o << " rad/s) and its position within its limits, at every control tick.\n";
  return o.str();
}

}  // namespace

std::string task_in_words(const exec::TaskSpec& task, const CompileContext& context) {
  std::ostringstream o;
  o << task.description;
  if (!task.description.empty() && task.description.back() != '\n') o << "\n";
  const models::SceneSpec& sc = task.scene;
  if (const models::CartPoleSpec* cart_pole = sc.find<models::CartPoleSpec>()) {
    const models::CartPoleSpec& cp = *cart_pole;
    o << "\nScene: a cart-pole: cart_mass " << fmt(cp.cart_mass) << " kg, pole_mass " << fmt(cp.pole_mass) << " kg ("
      << (cp.uniform_pole ? "a uniform rod" : "a point mass at the tip") << "), pole_length " << fmt(cp.pole_length)
      << " m, pin_damping " << fmt(cp.pin_damping) << " N m s/rad; pole joint \"" << task.balance.pole_joint
      << "\".\n";
  }
  if (const models::DoorSpec* door = sc.find<models::DoorSpec>()) o << door_in_words(*door);
  if (const models::WipeSpec* wipe = sc.find<models::WipeSpec>()) o << wipe_in_words(*wipe);
  for (const models::BoxSpec& b : sc.boxes)
    o << "Scene: a static box \"" << b.name << "\" centred at " << fmt_vector(b.center) << " m, size "
      << fmt_vector(b.size) << " m.\n";
  o << "Initial state: the arm " << (task.arm_at_home ? "at its home configuration" : "at the given configuration");
  for (const auto& [joint, q] : task.initial_joints) o << ", " << joint << " = " << fmt(q);
  o << ".\n";
  if (task.success_kind == "balance") {
    const exec::BalanceCriterion& b = task.balance;
    o << "Success criterion (balance): |" << b.pole_joint << "| below " << fmt(b.angle_tolerance) << " rad from "
      << fmt(b.settle_time) << " s on to the end of the " << fmt(task.duration) << " s run; the end effector's x "
      << "and z within " << fmt(b.ee_xz_tolerance) << " m of the start and its orientation within "
      << fmt(b.ee_orientation_tolerance) << " rad over the run; its y within " << fmt(b.ee_y_max_deviation)
      << " m of the start over the run and within " << fmt(b.ee_y_final_tolerance) << " m at the end.\n";
  }
  if (task.success_kind == "open_door") o << open_door_criterion_in_words(task);
  if (task.success_kind == "wipe") o << wipe_criterion_in_words(task);
  o << kind_obligations_in_words(task);
  // Template queries: model quantities every designer may use in its blocks (synth/design_compiler.h).
  const lang::Builtins builtins = make_template_builtins(context);
  const lang::NativeFunction& q = builtins.functions.at("arm_inertia_along");
  o << "Template queries (design language): arm_inertia_along(axis), the arm's operational-space inertia in kg "
       "along a unit world direction at the start configuration with the other end-effector axes held; at the "
       "start: ";
  const char* names[] = {"[1, 0, 0]", "[0, 1, 0]", "[0, 0, 1]"};
  for (int k = 0; k < 3; ++k) {
    lang::CallArgs a;
    a.positional.push_back(lang::Value::vector(Eigen::Vector3d::Unit(k)));
    o << (k ? ", " : "") << "arm_inertia_along(" << names[k] << ") = " << fmt(q.fn(a).as_number()) << " kg";
  }
  o << ".\n";
  return o.str();
}

namespace {

// The steps a finding implicates, where that can be known from what the obligation checks (issue 15).
const std::map<std::string, std::string>& implicated_steps() {
  static const std::map<std::string, std::string> m = {
      {"interface", "task_converter, tracking_converter (a port's shape, or a converter failing on sample inputs)"},
      {"riccati", "task_model, task_controller (the weights or the model's A, B)"},
      {"model_stability", "task_model, task_controller"},
      {"model_fidelity", "task_model, task_converter (a sign, a missing term, the state's order or units)"},
      {"plant_stability", "tracking_controller, tracking_converter, task_converter, task_controller"},
      {"impedance_passivity", "tracking_controller (its cartesian_stiffness and cartesian_damping)"},
      {"task_convergence", "task_converter, tracking_converter, task_controller"},
      {"task_success", "task_controller, tracking_controller, the converters (the targets they compute)"}};
  return m;
}

// CertificationOutcome::findings() with the step each finding implicates, and the too-slow note.
std::string findings_for_designer(const CertificationOutcome& c) {
  std::string s = c.findings();
  const bool slow = c.too_slow;
  for (const verify::Obligation& o : c.obligations) {
    if (o.status == verify::ObligationStatus::kCertified) continue;
    const auto it = implicated_steps().find(o.name);
    if (it != implicated_steps().end()) s += "  " + o.name + " implicates the steps: " + it->second + "\n";
  }
  if (slow)
    s += "The design is too slow to check: a time budget ran out. Make the converters and controllers cheaper "
         "(no long loops per call).\n";
  return s;
}

// The steps the failed success checks implicate, as " (failed: ...; implicated steps: ...)".
std::string implicated_by_checks(const exec::SuccessReport& success) {
  std::vector<std::string> failed;
  for (const exec::CriterionCheck& c : success.checks)
    if (!c.passed) failed.push_back(c.name);
  if (failed.empty()) return "";
  return " (failed checks: " + join(failed) +
         "; implicated steps: task_controller, tracking_controller, task_converter, tracking_converter)";
}

// The run ends after a dialogue none of whose answers was accepted: the later dialogues would only work on the
// blank design (issue 15).
SynthesisResult& stopped_early(SynthesisResult& result, const Design& design, ChatSource& source,
                               const std::string& dialogue) {
  result.service_notes = source.service_notes();
  result.design = design;
  result.design_text = design.canonical_text();
  result.verdict = "the " + dialogue + " dialogue ended without an accepted answer (" +
                   std::to_string(result.dialogues.back().rounds) +
                   " answer(s)): stopped early; nothing was verified and nothing executed";
  result.exit_code = 1;
  return result;
}

}  // namespace

const char* to_string(PromptMode m) {
  switch (m) {
    case PromptMode::kApi: return "api";
    case PromptMode::kHierarchy: return "hierarchy";
    case PromptMode::kTemplate: return "template";
    case PromptMode::kFull: return "full";
  }
  return "full";
}

PromptMode prompt_mode_from_string(const std::string& s) {
  for (PromptMode m : {PromptMode::kApi, PromptMode::kHierarchy, PromptMode::kTemplate, PromptMode::kFull})
    if (s == to_string(m)) return m;
  throw InputError("--mode: expected one of api, hierarchy, template, full, found \"" + s + "\"");
}

// The arm's joint axes at the start, from the robot's description (URDF), in the world frame: what a designer
// needs to write kinematics from the body poses without knowing the robot's conventions.
std::string arm_joints_text(const CompileContext& context) {
  const models::RobotDescription robot = models::load_urdf(models::urdf_path(context.robot));
  const Eigen::VectorXd& q = context.sample.arm_position;
  if (static_cast<std::size_t>(q.size()) != robot.bodies.size()) return "";
  std::ostringstream o;
  o << "\n- the arm's joints at the start, in the order of measured_arm_position (world frame, from the robot's "
       "description; a revolute joint turns the bodies after it about its axis):";
  for (const models::TreeBody& b : robot.bodies) {
    const Eigen::Isometry3d X = robot.link_pose(b.link, q);
    o << "\n    " << b.joint << ": " << models::to_string(b.type) << ", axis " << fmt_vector(X.linear() * b.axis)
      << " through " << fmt_vector(X.translation()) << ", moves body " << b.link;
  }
  return o.str();
}

std::string measurements_text(const CompileContext& context) {
  const models::Measurements& y = context.sample;
  std::ostringstream o;
  o << "- measured_arm_position: vector (" << y.arm_position.size() << "), joint angles Actuator1.. in rad: "
    << fmt_vector(y.arm_position) << "\n";
  o << "- measured_arm_velocity: vector (" << y.arm_velocity.size() << "), rad/s: " << fmt_vector(y.arm_velocity)
    << "\n";
  o << "- measured_ee_pose: vector (6), [roll, pitch, yaw, x, y, z] of the end effector in the world frame (rad, m): "
    << fmt_vector(y.ee_pose) << "\n";
  o << "- measured_ee_twist: vector (6), [wx, wy, wz, vx, vy, vz] (rad/s, m/s): " << fmt_vector(y.ee_twist) << "\n";
  o << "- measured_ee_wrench: vector (6), [mx, my, mz, fx, fy, fz] the environment applies at the end effector "
       "(N m, N): "
    << fmt_vector(y.ee_wrench) << "\n";
  o << "- measured_joint_states: dict joint name -> {\"positions\": vector (1), \"velocities\": vector (1)}:";
  for (const auto& [name, js] : y.joint_states)
    o << "\n    " << name << ": positions " << fmt_vector(js.positions) << ", velocities " << fmt_vector(js.velocities);
  o << "\n- measured_body_poses: dict body name -> vector (6) [roll, pitch, yaw, x, y, z]:";
  for (const auto& [name, p] : y.body_poses) o << "\n    " << name << ": " << fmt_vector(p);
  o << "\n- measured_body_velocities: dict body name -> vector (6) [wx, wy, wz, vx, vy, vz] (bodies as above)";
  o << arm_joints_text(context);
  o << "\n- controller_parameters: dict of constants of the run:";
  for (const auto& [name, v] : context.controller_parameters)
    o << "\n    " << name << ": vector (" << v.size() << ") " << fmt_vector(v);
  o << "\n";
  return o.str();
}

std::string evaluation_text(const exec::RunResult& run, const exec::SuccessReport& success,
                            const CompiledDesign& design, const exec::TaskSpec& task, double metric_interval) {
  std::ostringstream o;
  const exec::Trajectory& tr = run.trajectory;
  o << "Simulation rollout from the task's initial state on the simulated plant (" << fmt(task.duration) << " s at "
    << fmt(task.control_rate) << " Hz, zero-order hold): " << exec::to_string(run.status)
    << (run.message.empty() ? "" : " (" + run.message + ")") << ", reached t = " << fmt(run.end_time) << " s\n";
  o << "Success criterion (" << task.success_kind << "): " << exec::to_string(success.status) << "\n";
  for (const exec::CriterionCheck& c : success.checks)
    o << "- " << c.name << ": " << (c.passed ? "passed" : "FAILED") << " (value " << fmt(c.value) << ", threshold "
      << fmt(c.threshold) << "): " << c.detail << "\n";
  if (tr.samples.empty()) return o.str();

  // Sample indices every metric_interval.
  const double T = tr.control_period > 0 ? tr.control_period : task.control_period();
  const std::size_t stride = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(metric_interval / T)));
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < tr.samples.size(); i += stride) idx.push_back(i);
  if (idx.back() != tr.samples.size() - 1) idx.push_back(tr.samples.size() - 1);

  std::vector<std::pair<std::string, std::vector<double>>> series;
  const Eigen::Index p = tr.samples.front().task_state.size(), m = tr.samples.front().task_control.size();
  for (Eigen::Index k = 0; k < p; ++k) {
    std::vector<double> v;
    for (std::size_t i : idx) v.push_back(tr.samples[i].task_state.size() > k ? tr.samples[i].task_state[k] : NAN);
    series.emplace_back("task_state[" + std::to_string(k) + "]", std::move(v));
  }
  for (Eigen::Index k = 0; k < m; ++k) {
    std::vector<double> v;
    for (std::size_t i : idx) v.push_back(tr.samples[i].task_control.size() > k ? tr.samples[i].task_control[k] : NAN);
    series.emplace_back("task_control[" + std::to_string(k) + "]", std::move(v));
  }
  {
    models::Plant plant(task.plant_spec());
    const Eigen::VectorXd limits = plant.effort_limits();
    std::vector<double> v;
    int saturated_ticks = 0;
    for (const auto& s : tr.samples)
      for (bool b : s.saturated) saturated_ticks += b ? 1 : 0;
    for (std::size_t i : idx) v.push_back((tr.samples[i].tau.cwiseAbs().array() / limits.array()).maxCoeff());
    series.emplace_back("max_torque_fraction_of_limit", std::move(v));
    o << "Torque saturation: " << saturated_ticks << " joint-ticks clipped at the effort limits\n";
    if (!design.metrics.empty()) {
      std::vector<std::vector<double>> values(design.metrics.size());
      std::string failure;
      for (std::size_t i : idx) {
        const exec::TrajectorySample& s = tr.samples[i];
        plant.set_state(s.q, s.qdot);
        plant.set_time(s.time);
        models::Measurements y = plant.measurements();
        std::vector<double> mv(design.metrics.size(), NAN);
        if (failure.empty()) {
          try {
            mv = design.evaluate_metrics(y);
          } catch (const Error& e) {
            failure = "at t = " + fmt(s.time) + " s: " + e.what();
          }
        }
        for (std::size_t k = 0; k < mv.size(); ++k) values[k].push_back(mv[k]);
      }
      if (!failure.empty()) o << "A metric failed to evaluate " << failure << "\n";
      for (std::size_t k = 0; k < design.metrics.size(); ++k) series.emplace_back(design.metrics[k], values[k]);
    }
  }
  o << "Time series, one value every " << fmt(static_cast<double>(stride) * T) << " s from t = 0 to t = "
    << fmt(tr.samples[idx.back()].time) << " s:\n";
  for (const auto& [name, v] : series) {
    double max_abs = 0.0, t_max = 0.0;
    for (std::size_t k = 0; k < v.size(); ++k)
      if (std::isfinite(v[k]) && std::abs(v[k]) > max_abs) {
        max_abs = std::abs(v[k]);
        t_max = tr.samples[idx[k]].time;
      }
    o << "- " << name << ": max_abs " << fmt(max_abs) << " at t = " << fmt(t_max) << " s; final " << fmt(v.back())
      << "; values:";
    for (double x : v) o << " " << fmt(x);
    o << "\n";
  }
  return o.str();
}

namespace {

SynthesisResult& synthesize_within_budget(const exec::TaskSpec& task, const std::string& task_text,
                                          ChatSource& source, const SynthesisOptions& options,
                                          SynthesisResult& result) {
  require(options.max_reflections >= 0 && options.max_parameter_rounds >= 1 && options.metric_interval > 0.0,
          "synthesize: invalid options");
  const std::string dir = options.prompts_dir.empty() ? default_prompts_dir() : options.prompts_dir;
  const CompileContext context = make_compile_context(task);
  const ModePlan plan = plan_of(options.mode);
  // The system message: the method, then the prompt mode of the ablation study.
  const std::string system = render_prompt(load_prompt("system", dir), {}) + "\n" +
                             render_prompt(load_prompt(std::string("mode_") + to_string(options.mode), dir), {});
  auto steps_text = [](const std::vector<std::string>& steps) {
    std::string t;
    for (const std::string& st : steps) t += "<" + st + ">\n";
    return t;
  };
  auto render = [&](const std::string& name, const std::map<std::string, std::string>& values) {
    return render_prompt(load_prompt(name, dir), values);
  };
  const std::string described = task_in_words(task, context);
  const std::string measurements = measurements_text(context);
  const std::string catalogue = controllers::catalogue_yaml();

  result.designer = options.designer_description.empty() ? source.describe() : options.designer_description;
  Design design = Design::blank();
  for (const auto& [step, text] : plan.fixed) design.replace_step(step, text);
  std::set<std::string> written;  // the steps whose text the designer wrote (accepted answers)
  const int answers = 1 + options.max_reflections;

  auto reflection_of = [&](const std::string& name) {
    return [&, name](const Feedback& fb, const Design& d) {
      return render(name, {{"errors", fb.errors}, {"current_design", d.canonical_text()}});
    };
  };
  auto summary_of = [&](const std::string& name) {
    return [&, name](const Design& d) { return render(name, {{"current_design", d.canonical_text()}}); };
  };

  // 1. Strategy.
  std::string summary = "(the strategy was fixed by the prompt mode: " + std::string(to_string(options.mode)) + ")";
  if (!plan.strategy.empty()) {
    DialogueText t;
    t.name = "strategy";
    t.opening = render("strategy", {{"task_description", described},
                                    {"measurements", measurements},
                                    {"template_catalogue", catalogue},
                                    {"steps", steps_text(plan.strategy)}});
    t.steps = plan.strategy;
    t.reflection = reflection_of("strategy_reflection");
    t.summary = summary_of("strategy_summary");
    bool accepted = false;
    result.dialogues.push_back(run_dialogue(source, system, t, answers, design, written,
                                            accepted_unless_throws([&](const Design& d) { check_strategy(d, context); }),
                                            options.progress, accepted, false, options.transcript));
    if (!accepted) return stopped_early(result, design, source, "strategy");
    summary = result.dialogues.back().summary;
  }

  // 2. Data flow.
  {
    std::string ports;
    try {
      ports = ports_text(check_strategy(design, context));
    } catch (const Error& e) {
      ports = std::string("(the strategy does not evaluate: ") + e.what() + ")\n";
    }
    DialogueText t;
    t.name = "data_flow";
    t.opening = render("data_flow", {{"task_description", described},
                                     {"summary", summary},
                                     {"current_design", design.canonical_text()},
                                     {"measurements", measurements},
                                     {"template_catalogue", ports},
                                     {"steps", steps_text(plan.data_flow)}});
    t.steps = plan.data_flow;
    t.reflection = reflection_of("data_flow_reflection");
    t.summary = summary_of("data_flow_summary");
    bool accepted = false;
    result.dialogues.push_back(run_dialogue(source, system, t, answers, design, written,
                                            accepted_unless_throws([&](const Design& d) { compile_design(d, context); }),
                                            options.progress, accepted, false, options.transcript));
    if (!accepted) return stopped_early(result, design, source, "data_flow");
    summary = result.dialogues.back().summary;
  }

  // 3. Parameters: every candidate is compiled, certified and rolled out; the evidence opens and feeds the
  // dialogue. Evaluations are kept by the design's control text: the canonical text without the metrics step,
  // which is not part of the control system (a new metric re-evaluates only the metric time series, on the same
  // rollout), so no design is certified twice.
  std::map<std::string, Evaluation> evaluations;
  auto evaluation_of = [&](const Design& d, const CompiledDesign& compiled) -> const Evaluation& {
    Design control = d;
    control.replace_step("metrics", "");
    const std::string key = control.canonical_text();
    auto it = evaluations.find(key);
    if (it == evaluations.end()) {
      it = evaluations.emplace(key, evaluate_design(compiled, task, context, options)).first;
    } else {
      it->second.metrics_text =
          evaluation_text(it->second.rollout, it->second.success, compiled, task, options.metric_interval);
    }
    return it->second;
  };
  // Compile errors throw (the design does not compile); everything after compilation is evidence.
  auto evaluate = [&](const Design& d, Feedback& fb) {
    const CompiledDesign compiled = compile_design(d, context);
    const Evaluation& e = evaluation_of(d, compiled);
    fb.compiled = true;
    fb.metrics = e.metrics_text;
    const bool certified = !options.certify || e.certification.status() == verify::ObligationStatus::kCertified;
    const bool succeeded = e.success.status == exec::SuccessStatus::kSucceeded;
    fb.accepted = certified && succeeded;
    std::vector<std::string> failing, failed_checks;
    if (options.certify)
      for (const verify::Obligation& o : e.certification.obligations)
        if (o.status != verify::ObligationStatus::kCertified) {
          failing.push_back(o.name + " " + verify::to_string(o.status));
          fb.findings.push_back(o.name + " " + verify::to_string(o.status) + ": " + first_line(o.message, 140));
        }
    for (const exec::CriterionCheck& c : e.success.checks)
      if (!c.passed) {
        failed_checks.push_back(c.name);
        fb.findings.push_back(c.name + " FAILED: " + first_line(c.detail, 140));
      }
    fb.verdict = fb.accepted ? (options.certify ? "accepted: certified, and the rollout met the success criterion"
                                                : "accepted: the rollout met the success criterion (not verified)")
                             : "not accepted: " +
                                   (options.certify ? (certified ? std::string("certified")
                                                                 : "not certified (" + join(failing) + ")")
                                                    : std::string("not verified")) +
                                   (succeeded ? "; the rollout met the success criterion"
                                              : "; the rollout failed " + join(failed_checks));
    if (options.certify) {
      fb.counterexamples = findings_for_designer(e.certification);
      if (!certified)
        fb.errors += "The verifier did not certify the design (" +
                     std::string(verify::to_string(e.certification.status())) + "): see the findings below.\n";
    } else {
      fb.counterexamples = "(verification not requested: no obligations were checked)\n";
    }
    if (!succeeded)
      fb.errors += "The simulation rollout did not meet the success criterion" + implicated_by_checks(e.success) +
                   ": see the time series.\n";
  };
  {
    Feedback initial;
    try {
      evaluate(design, initial);
    } catch (const Error& e) {
      const std::string what =
          initial.compiled ? "the design compiled but could not be evaluated" : "the design does not compile";
      initial.errors = "The current design " +
                       std::string(initial.compiled ? "compiled but could not be evaluated: " : "does not compile: ") +
                       e.what() + "\n";
      initial.metrics = "(no rollout: " + what + ": " + e.what() + ")\n";
      initial.counterexamples = "(no verification: " + what + ")\n";
    }
    DialogueText t;
    t.name = "parameters";
    t.opening = render("parameters", {{"task_description", described},
                                      {"summary", summary},
                                      {"current_design", design.canonical_text()},
                                      {"metrics", initial.metrics},
                                      {"counterexamples", initial.counterexamples},
                                      {"steps", steps_text(plan.parameters)}});
    t.steps = plan.parameters;
    t.require_all_first = false;
    if (!initial.accepted) {
      t.opening_findings = initial.errors + initial.counterexamples;
      t.opening_findings_list = findings_sent_by(initial);
    }
    t.reflection = [&](const Feedback& fb, const Design& d) {
      return render("parameters_reflection", {{"errors", fb.errors.empty() ? "(no errors)" : fb.errors},
                                              {"counterexamples", fb.counterexamples.empty() ? "(none)" : fb.counterexamples},
                                              {"metrics", fb.metrics.empty() ? "(no rollout)" : fb.metrics},
                                              {"current_design", d.canonical_text()}});
    };
    t.summary = summary_of("parameters_summary");
    Feedback last = initial;
    bool accepted = false;
    result.dialogues.push_back(
        run_dialogue(source, system, t, options.max_parameter_rounds, design, written, [&](const Design& d) {
          Feedback fb;
          // Keep the previous evidence when the candidate does not compile, so the designer still sees it.
          fb.metrics = last.metrics;
          fb.counterexamples = last.counterexamples;
          try {
            evaluate(d, fb);
          } catch (const Error& e) {
            fb.errors = std::string(fb.compiled ? "The design compiled but could not be evaluated: "
                                                : "The design does not compile: ") +
                        e.what() + "\n";
          }
          last = fb;
          return fb;
        },
        options.progress, accepted, true, options.transcript));
  }

  // 4. The final design: compile, certificate, gate, execution.
  result.service_notes = source.service_notes();
  result.design = design;
  result.design_text = design.canonical_text();
  try {
    result.compiled.emplace(compile_design(design, context));
  } catch (const Error& e) {
    result.verdict = std::string("the final design does not compile: ") + e.what();
    result.exit_code = 1;
    return result;
  }
  if (!options.certify) {
    result.verdict = "not certified (--certify not given): nothing was verified and nothing executed";
    result.exit_code = 1;
    return result;
  }
  // The certificate's samples are fresh (drawn from the design's and the task's hashes after the design was
  // fixed, never from the dialogue's stream): the final design is certified again, whatever the dialogue saw.
  try {
    result.evaluation = evaluation_of(design, *result.compiled);
  } catch (const Error& e) {  // the rollout failed: the certificate below says what the obligations found
    result.evaluation.emplace();
    result.evaluation->metrics_text = std::string("(no rollout: ") + e.what() + ")\n";
  }
  CertifyOptions final_options = options.certify_options;
  final_options.stream = exec::SampleStream::kCertificate;
  final_options.obligation_budget = options.obligation_budget;
  if (options.progress && !final_options.progress)
    final_options.progress = [&](const std::string& what) { options.progress("certificate: " + what); };
  result.evaluation->certification = certify_design(*result.compiled, task, context, final_options);
  const CertificationOutcome& cert = result.evaluation->certification;
  Json extra = certificate_extra(cert, task);
  extra["mode"] = to_string(options.mode);
  result.certificate =
      verify::make_certificate(result.design_text, task_text, result.designer, cert.obligations, extra);
  GateOptions gate = options.gate;
  if (options.progress && !gate.progress)
    gate.progress = [&](const std::string& what) { options.progress("gate: " + what); };
  result.gate_report = check_design_certificate(result.certificate->to_json(), "certificate", result.design_text, task,
                                                task_text, gate);
  result.certificate_check = result.gate_report->check;
  const verify::ObligationStatus status = result.certificate->status();
  result.gate_open = status == verify::ObligationStatus::kCertified && result.certificate_check->ok();
  if (!result.gate_open) {
    std::vector<std::string> failing;
    for (const verify::Obligation& o : cert.obligations)
      if (o.status != verify::ObligationStatus::kCertified) failing.push_back(o.name + " " + verify::to_string(o.status));
    result.verdict = status != verify::ObligationStatus::kCertified
                         ? "not certified (" + join(failing) + "): the gate refused execution"
                         : "the certificate does not check (" + join(result.certificate_check->mismatches, "; ") +
                               "): the gate refused execution";
    result.exit_code = status != verify::ObligationStatus::kCertified ? exit_code_for(status) : 1;
    return result;
  }
  // The gate is open: the very control system that was certified runs on a fresh plant.
  if (options.progress) options.progress("gate open: executing on the Simbody plant");
  try {
    result.run = exec::run_task(*result.compiled->system, task);
  } catch (const Error& e) {
    result.verdict = std::string("certified, but the execution stopped: ") + e.what();
    result.exit_code = 1;
    return result;
  }
  result.success = exec::evaluate_task(*result.run, task);
  const bool ok = result.success->status == exec::SuccessStatus::kSucceeded;
  result.verdict = ok ? "certified and succeeded" : "certified, but the execution failed the success criterion";
  result.exit_code = ok ? 0 : 1;
  return result;
}

}  // namespace

SynthesisResult synthesize(const exec::TaskSpec& task, const std::string& task_text, ChatSource& source,
                           const SynthesisOptions& options) {
  require(options.time_budget >= 0.0 && options.obligation_budget >= 0.0, "synthesize: negative time budget");
  SynthesisResult result;
  const ScopedDeadline budget(options.time_budget);
  try {
    synthesize_within_budget(task, task_text, source, options, result);
  } catch (const BudgetExhausted& e) {
    if (!budget.expired()) throw;  // an enclosing budget (a benchmark's): its owner reports it
    result.gate_open = false;
    result.run.reset();
    result.success.reset();
    if (result.design_text.empty()) result.design_text = result.design.canonical_text();
    result.verdict = "inconclusive: the synthesis time budget of " + fmt(budget.seconds()) + " s ran out (" +
                     e.what() + "): the design is too slow to check; nothing executed";
    result.exit_code = exit_code_for(verify::ObligationStatus::kInconclusive);
  }
  return result;
}

namespace {

// One series per component of a recorded vector, labelled `labels[k]`.
template <typename Get>
std::vector<reports::Series> component_series(const exec::Trajectory& tr, Get get, const std::vector<std::string>& labels) {
  std::vector<double> t;
  for (const auto& s : tr.samples) t.push_back(s.time);
  std::vector<reports::Series> out;
  for (std::size_t k = 0; k < labels.size(); ++k) {
    reports::Series s{labels[k], t, {}};
    for (const auto& smp : tr.samples) {
      const Eigen::VectorXd& v = get(smp);
      s.y.push_back(v.size() > static_cast<Eigen::Index>(k) ? v[static_cast<Eigen::Index>(k)] : NAN);
    }
    out.push_back(std::move(s));
  }
  return out;
}

reports::TimeSeriesPlot time_plot(std::string title, std::string y_label, std::vector<reports::Series> series) {
  reports::TimeSeriesPlot p;
  p.title = std::move(title);
  p.x_label = "time (s)";
  p.y_label = std::move(y_label);
  p.series = std::move(series);
  return p;
}

void add_pole_plot(const exec::TaskSpec& task, const exec::Trajectory& tr, const std::string& prefix,
                   reports::SynthesisReport& r) {
  const auto& names = tr.joint_names;
  const auto pit = std::find(names.begin(), names.end(), task.balance.pole_joint);
  if (pit == names.end()) return;
  const Eigen::Index j = pit - names.begin();
  const auto pole = component_series(tr, [j](const exec::TrajectorySample& s) -> Eigen::VectorXd {
    return Eigen::VectorXd::Constant(1, s.q[j]);
  }, {task.balance.pole_joint + " angle (rad)"});
  const double tol = task.balance.angle_tolerance;
  const std::string band = "success band +-" + fmt(tol) + " rad";
  reports::TimeSeriesPlot p = time_plot(prefix + "pole angle", "angle (rad)", pole);
  p.reference_lines = {{tol, band}, {-tol, band}};
  p.vertical_lines.push_back({task.balance.settle_time, "settle time " + fmt(task.balance.settle_time) + " s"});
  r.plots.push_back(std::move(p));
}

void add_run_plots(const exec::TaskSpec& task, const exec::RunResult& run, const controllers::LinearModel* lin,
                   const std::string& prefix, reports::SynthesisReport& r) {
  const exec::Trajectory& tr = run.trajectory;
  const auto& first = tr.samples.front();
  const std::vector<std::string> none;
  if (first.task_state.size() > 0)
    r.plots.push_back(time_plot(
        prefix + "task state (labels and units as the design declares them)", "task state",
        component_series(tr, [](const exec::TrajectorySample& s) -> const Eigen::VectorXd& { return s.task_state; },
                         component_labels(lin ? lin->state_names : none, "z", first.task_state.size()))));
  if (first.task_control.size() > 0)
    r.plots.push_back(time_plot(
        prefix + "task control (labels and units as the design declares them)", "task control",
        component_series(tr, [](const exec::TrajectorySample& s) -> const Eigen::VectorXd& { return s.task_control; },
                         component_labels(lin ? lin->input_names : none, "v", first.task_control.size()))));
  std::vector<std::string> joints;
  for (Eigen::Index k = 0; k < first.tau.size(); ++k)
    joints.push_back((static_cast<std::size_t>(k) < tr.joint_names.size() ? tr.joint_names[static_cast<std::size_t>(k)]
                                                                           : "tau[" + std::to_string(k) + "]") + " (N m)");
  r.plots.push_back(time_plot(
      prefix + "joint torques", "torque (N m)",
      component_series(tr, [](const exec::TrajectorySample& s) -> const Eigen::VectorXd& { return s.tau; }, joints)));
  if (task.success_kind == "balance") add_pole_plot(task, tr, prefix, r);
}

void add_certification_plots(const SynthesisResult& result, const controllers::LinearModel* lin,
                             reports::SynthesisReport& r) {
  const CertificationOutcome& c = result.evaluation->certification;
  if (c.model_eigenvalues.size() > 0)
    r.eigenvalues.push_back({"task model closed loop eig(A - B K)", c.model_eigenvalues, false, {}});
  if (c.plant_eigenvalues.size() > 0)
    r.eigenvalues.push_back({"plant one-period map eig(Phi) at the equilibrium", c.plant_eigenvalues, true,
                             neutral_eigenvalues(r.certificate)});
  const exec::SampledTaskTrajectories& st = c.sampled;
  if (st.states.empty()) return;
  const std::string note = samples_drawn_note(r.certificate, "task_convergence", st.states.size());
  const std::vector<std::string> none;
  const std::vector<std::string> labels = component_labels(lin ? lin->state_names : none, "z", st.states.front().rows());
  for (Eigen::Index k = 0; k < st.states.front().rows(); ++k) {
    reports::TimeSeriesPlot plot;
    plot.title = "task_convergence samples: " + labels[static_cast<std::size_t>(k)];
    plot.x_label = "time (s)";
    plot.y_label = labels[static_cast<std::size_t>(k)];
    plot.legend_note = note;
    for (std::size_t i = 0; i < st.states.size(); ++i) {
      reports::Series s{st.labels[i], st.times, {}};
      for (Eigen::Index j = 0; j < st.states[i].cols(); ++j) s.y.push_back(st.states[i](k, j));
      plot.series.push_back(std::move(s));
    }
    r.sampled.push_back(std::move(plot));
  }
  for (auto& p : convergence_ratio_plots(r.certificate, st, note)) r.sampled.push_back(std::move(p));
}

}  // namespace

reports::SynthesisReport make_report(const exec::TaskSpec& task, const SynthesisResult& result,
                                     const SynthesisOptions& options) {
  reports::SynthesisReport r;
  r.task_name = task.name;
  r.task_file = task.source;
  r.task_description = task.description;
  r.designer = result.designer;
  r.mode = to_string(options.mode);
  r.version = kVersion;
  r.created = result.certificate ? result.certificate->created : utc_timestamp(std::chrono::system_clock::now());
  r.verdict = result.verdict;
  r.exit_code = result.exit_code;
  r.design_text = result.design_text;
  if (result.certificate) r.certificate = result.certificate->to_json();
  if (result.certificate_check) r.certificate_check = result.certificate_check->to_json();
  if (result.success) r.success = result.success->to_json();
  r.dialogues = result.dialogues;
  r.designer_notes = result.service_notes;

  const exec::RunResult* run = result.run ? &*result.run : nullptr;
  std::string prefix;
  if (run) {
    r.execution = "executed " + fmt(task.duration) + " s at " + fmt(task.control_rate) +
                  " Hz on the Simbody plant behind the gate: " + exec::to_string(run->status) +
                  (run->message.empty() ? "" : " (" + run->message + ")");
  } else if (result.evaluation) {
    run = &result.evaluation->rollout;
    prefix = "simulation rollout (not executed): ";
    r.execution = "not executed: " + result.verdict + ". The plots show the verifier's simulation rollout.";
    r.success = result.evaluation->success.to_json();
  } else {
    r.execution = "not executed: " + result.verdict;
  }
  const controllers::LinearModel* lin =
      result.compiled ? std::get_if<controllers::LinearModel>(&result.compiled->task_model) : nullptr;
  if (run && !run->trajectory.samples.empty()) add_run_plots(task, *run, lin, prefix, r);
  if (result.evaluation) add_certification_plots(result, lin, r);
  r.obligations_not_run = obligations_not_run(r.certificate, options.certify,
                                              result.compiled ? &*result.compiled : nullptr, task, r.mode);
  r.generalisation = generalisation_ranges(task);
  r.generalisation_note = generalisation_note(task);
  if (!options.certify) r.checks_not_run.push_back("No obligation was checked: --certify was not given.");
  for (const std::string& s : certification_limits()) r.checks_not_run.push_back(s);
  return r;
}

}  // namespace mcv::synth

#include "exec/task_spec.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/format.h"
#include "core/io.h"
#include "controllers/template.h"
#include "core/suggest.h"
#include "exec/obligation.h"
#include "geometry/scene_collision.h"
#include "verify/certificate.h"
#include "verify/sampling.h"

namespace mcv::exec {
namespace {

// Reads fields of one YAML file with errors that name the file, the dotted field path and the line.
class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const YAML::Node& node, const std::string& field, const std::string& what) const {
    std::string where = path_ + ": field \"" + field + "\"";
    if (node.IsDefined() && node.Mark().line >= 0) where += " (line " + std::to_string(node.Mark().line + 1) + ")";
    throw InputError(where + ": " + what);
  }

  std::string found(const YAML::Node& node) const {
    if (!node.IsDefined() || node.IsNull()) return "nothing";
    if (node.IsScalar()) return "\"" + node.Scalar() + "\"";
    return node.IsSequence() ? "a list" : "a mapping";
  }

  const YAML::Node require_map(const YAML::Node& parent, const std::string& key, const std::string& field) const {
    const YAML::Node n = parent[key];
    if (!n.IsDefined() || !n.IsMap()) fail(n.IsDefined() ? n : parent, field, "expected a mapping, found " + found(n));
    return n;
  }

  std::string string(const YAML::Node& parent, const std::string& key, const std::string& field) const {
    const YAML::Node n = parent[key];
    if (!n.IsDefined() || !n.IsScalar() || n.Scalar().empty()) {
      fail(n.IsDefined() ? n : parent, field, "expected a non-empty string, found " + found(n));
    }
    return n.Scalar();
  }

  double number(const YAML::Node& node, const std::string& field) const {
    double v = NAN;
    if (!node.IsScalar() || !YAML::convert<double>::decode(node, v) || !std::isfinite(v)) {
      fail(node, field, "expected a finite number, found " + found(node));
    }
    return v;
  }

  // Optional number with a default; `positive` / `nonnegative` restrict it.
  double number_or(const YAML::Node& parent, const std::string& key, const std::string& field, double fallback,
                   bool positive, bool nonnegative = false) const {
    const YAML::Node n = parent[key];
    if (!n.IsDefined() || n.IsNull()) return fallback;
    const double v = number(n, field);
    if (positive && !(v > 0.0)) fail(n, field, "expected a positive number, found " + found(n));
    if (nonnegative && v < 0.0) fail(n, field, "expected a non-negative number, found " + found(n));
    return v;
  }

  bool boolean_or(const YAML::Node& parent, const std::string& key, const std::string& field, bool fallback) const {
    const YAML::Node n = parent[key];
    if (!n.IsDefined() || n.IsNull()) return fallback;
    bool v = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) fail(n, field, "expected true or false, found " + found(n));
    return v;
  }

  // Every key of the mapping `node` must be in `known`: the first other one fails naming it, its line, the
  // closest known key and the known ones. `field` is the mapping's dotted path ("" at the top level).
  void known_keys(const YAML::Node& node, const std::string& field, const std::vector<std::string>& known,
                  const char* what = "key") const {
    for (const auto& kv : node) {
      const std::string key = kv.first.Scalar();
      if (std::find(known.begin(), known.end(), key) != known.end()) continue;
      const std::string hint = did_you_mean(key, known);
      fail(kv.first, field.empty() ? key : field + "." + key,
           std::string("unknown ") + what + (hint.empty() ? "" : "; " + hint) + " (known: " + join_names(known) + ")");
    }
  }

  // An optional count in [1, verify::kMaxSampleCount] (samples, trials) with a default.
  std::size_t count_or(const YAML::Node& parent, const std::string& key, const std::string& field,
                       std::size_t fallback) const {
    const YAML::Node n = parent[key];
    if (!n.IsDefined() || n.IsNull()) return fallback;
    const double v = number(n, field);
    if (!(v >= 1.0) || v != std::floor(v) || v > static_cast<double>(verify::kMaxSampleCount))
      fail(n, field, "expected a positive integer of at most " + std::to_string(verify::kMaxSampleCount) +
                         " (the documented maximum sample count), found " + found(n));
    return static_cast<std::size_t>(v);
  }

  Eigen::VectorXd vector(const YAML::Node& node, const std::string& field, Eigen::Index size) const {
    if (!node.IsSequence() || (size >= 0 && static_cast<Eigen::Index>(node.size()) != size)) {
      fail(node, field,
           (size >= 0 ? "expected a list of " + std::to_string(size) + " numbers" : std::string("expected a list")) +
               ", found " + found(node) + (node.IsSequence() ? " of " + std::to_string(node.size()) : ""));
    }
    Eigen::VectorXd v(node.size());
    for (std::size_t i = 0; i < node.size(); ++i) {
      v[static_cast<Eigen::Index>(i)] = number(node[i], field + "[" + std::to_string(i) + "]");
    }
    return v;
  }

 private:
  std::string path_;
};

// A list of point clouds: [[[x, y, z], ...], ...].
std::vector<models::PointCloud> read_clouds(const Reader& r, const YAML::Node& node, const std::string& field) {
  if (!node.IsSequence()) r.fail(node, field, "expected a list of point clouds, found " + r.found(node));
  std::vector<models::PointCloud> clouds;
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string fi = field + "[" + std::to_string(i) + "]";
    if (!node[i].IsSequence()) r.fail(node[i], fi, "expected a list of points [x, y, z], found " + r.found(node[i]));
    models::PointCloud cloud;
    for (std::size_t j = 0; j < node[i].size(); ++j)
      cloud.push_back(r.vector(node[i][j], fi + "[" + std::to_string(j) + "]", 3));
    clouds.push_back(std::move(cloud));
  }
  return clouds;
}

// One scene element (models/scene.h): every key one of the kind's parameters, each in its range, then the
// kind's checks across fields, each error at the field's line.
std::shared_ptr<const models::SceneElement> read_scene_element(const Reader& r, const YAML::Node& node,
                                                               const models::SceneElementKind& kind) {
  const std::string f = "scene." + kind.name;
  if (!node.IsMap()) r.fail(node, f, "expected a mapping, found " + r.found(node));
  r.known_keys(node, f, kind.keys());
  std::shared_ptr<models::SceneElement> e = kind.make();
  for (const models::SceneParameter& p : kind.parameters) {
    const YAML::Node n = node[p.key];
    if (!n.IsDefined() || n.IsNull()) continue;
    const double v = p.flag ? (r.boolean_or(node, p.key, f + "." + p.key, false) ? 1.0 : 0.0)
                            : r.number(n, f + "." + p.key);
    const std::string what = p.check(v);
    if (!what.empty()) r.fail(n, f + "." + p.key, what + ", found " + r.found(n));
    p.set(*e, v);
  }
  for (const models::SceneCloudsParameter& c : kind.clouds) {
    const YAML::Node n = node[c.key];
    if (n.IsDefined() && !n.IsNull()) c.set(*e, read_clouds(r, n, f + "." + c.key));
  }
  if (const models::SceneFieldProblem bad = e->check_fields()) {
    YAML::Node n = node[bad.key];
    if (bad.index >= 0 && n.IsSequence() && static_cast<std::size_t>(bad.index) < n.size()) n = n[bad.index];
    r.fail(n.IsDefined() ? n : node, f + "." + bad.field(), bad.what);
  }
  return e;
}

void read_scene(const Reader& r, const YAML::Node& root, TaskSpec& t) {
  const YAML::Node scene = root["scene"];
  if (!scene.IsDefined() || scene.IsNull()) return;
  if (!scene.IsMap()) r.fail(scene, "scene", "expected a mapping, found " + r.found(scene));
  std::vector<std::string> keys;
  for (const models::SceneElementKind* k : models::scene_element_kinds()) keys.push_back(k->name);
  keys.push_back("boxes");
  r.known_keys(scene, "scene", keys);
  for (const auto& kv : scene) {
    const models::SceneElementKind* kind = models::find_scene_element_kind(kv.first.Scalar());
    if (kind != nullptr) t.scene.elements.push_back(read_scene_element(r, kv.second, *kind));
  }
  if (const YAML::Node boxes = scene["boxes"]; boxes.IsDefined()) {
    if (!boxes.IsSequence()) r.fail(boxes, "scene.boxes", "expected a list, found " + r.found(boxes));
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      const std::string f = "scene.boxes[" + std::to_string(i) + "]";
      const YAML::Node b = boxes[i];
      if (!b.IsMap()) r.fail(b, f, "expected a mapping, found " + r.found(b));
      r.known_keys(b, f, {"name", "center", "size"});
      models::BoxSpec box;
      box.name = r.string(b, "name", f + ".name");
      box.center = r.vector(b["center"], f + ".center", 3);
      box.size = r.vector(b["size"], f + ".size", 3);
      if (!(box.size.array() > 0.0).all()) r.fail(b["size"], f + ".size", "expected positive extents");
      t.scene.boxes.push_back(box);
    }
  }
}

void read_initial_state(const Reader& r, const YAML::Node& root, TaskSpec& t) {
  const YAML::Node init = root["initial_state"];
  if (!init.IsDefined() || init.IsNull()) return;
  if (!init.IsMap()) r.fail(init, "initial_state", "expected a mapping, found " + r.found(init));
  r.known_keys(init, "initial_state", {"arm", "joints"});
  if (const YAML::Node arm = init["arm"]; arm.IsDefined()) {
    if (arm.IsScalar() && arm.Scalar() == "home") {
      t.arm_at_home = true;
    } else if (arm.IsScalar() && arm.Scalar() == "start") {
      t.arm_at_home = false;
      t.arm_at_start = true;
    } else {
      t.arm_at_home = false;
      t.initial_arm = r.vector(arm, "initial_state.arm", -1);
    }
  }
  if (const YAML::Node joints = init["joints"]; joints.IsDefined()) {
    if (!joints.IsMap()) r.fail(joints, "initial_state.joints", "expected a mapping, found " + r.found(joints));
    for (const auto& kv : joints) {
      const std::string name = kv.first.Scalar();
      t.initial_joints[name] = r.number(kv.second, "initial_state.joints." + name);
    }
  }
}

// The task reader's fields of success: for a success kind (exec/success.h).
class SuccessFields final : public SuccessFieldReader {
 public:
  SuccessFields(const Reader& r, const YAML::Node& node) : r_(r), node_(node) {}
  double number(const std::string& key, double fallback, bool positive, bool nonnegative) const override {
    return r_.number_or(node_, key, "success." + key, fallback, positive, nonnegative);
  }
  std::string name(const std::string& key, const std::string& fallback) const override {
    if (!node_[key].IsDefined()) return fallback;
    return r_.string(node_, key, "success." + key);
  }

 private:
  const Reader& r_;
  const YAML::Node& node_;
};

void read_success(const Reader& r, const YAML::Node& root, TaskSpec& t) {
  const YAML::Node s = r.require_map(root, "success", "success");
  t.success_kind = r.string(s, "kind", "success.kind");
  std::vector<std::string> kinds;
  for (const SuccessKind& k : success_kinds()) kinds.push_back(k.name);
  const SuccessKind* kind = find_success_kind(t.success_kind);
  if (kind == nullptr) {
    const std::string hint = did_you_mean(t.success_kind, kinds);
    r.fail(s["kind"], "success.kind", "unknown kind \"" + t.success_kind + "\"" + (hint.empty() ? "" : "; " + hint) +
                                          " (known: " + join_names(kinds) + ")");
  }
  std::vector<std::string> keys = {"kind"};
  keys.insert(keys.end(), kind->keys.begin(), kind->keys.end());
  r.known_keys(s, "success", keys);
  kind->read(SuccessFields(r, s), t);
}

}  // namespace

SceneParameterRef find_scene_parameter(const models::SceneSpec& scene, const std::string& name) {
  const std::size_t dot = name.find('.');
  const std::string element = dot == std::string::npos ? "" : name.substr(0, dot);
  const std::string key = dot == std::string::npos ? name : name.substr(dot + 1);
  SceneParameterRef found;
  int matches = 0;
  for (std::size_t i = 0; i < scene.elements.size(); ++i) {
    const models::SceneElementKind& kind = scene.elements[i]->kind();
    if (!element.empty() && kind.name != element) continue;
    const models::SceneParameter* p = kind.find(key);
    if (p == nullptr || p->flag) continue;
    found = {static_cast<int>(i), p};
    ++matches;
  }
  return matches == 1 ? found : SceneParameterRef{};
}

std::vector<std::string> generalisation_parameters(const models::SceneSpec& scene) {
  std::map<std::string, int> uses;
  for (const auto& e : scene.elements)
    for (const models::SceneParameter& p : e->kind().parameters) ++uses[p.key];
  std::vector<std::string> out = {kInitialPoleAngle};
  for (const auto& e : scene.elements)
    for (const models::SceneParameter& p : e->kind().parameters)
      if (!p.flag) out.push_back(uses[p.key] == 1 ? p.key : e->kind().name + "." + p.key);
  return out;
}

namespace {

void read_generalisation(const Reader& r, const YAML::Node& root, TaskSpec& t) {
  const YAML::Node g = root["generalisation"];
  if (!g.IsDefined() || g.IsNull()) return;
  if (!g.IsMap()) r.fail(g, "generalisation", "expected a mapping, found " + r.found(g));
  r.known_keys(g, "generalisation", {"trials", "ranges"});
  t.generalisation_trials = static_cast<int>(r.count_or(g, "trials", "generalisation.trials",
                                                        static_cast<std::size_t>(t.generalisation_trials)));
  if (const YAML::Node ranges = g["ranges"]; ranges.IsDefined()) {
    if (!ranges.IsMap()) r.fail(ranges, "generalisation.ranges", "expected a mapping, found " + r.found(ranges));
    r.known_keys(ranges, "generalisation.ranges", generalisation_parameters(t.scene), "parameter");
    for (const auto& kv : ranges) {
      const std::string f = "generalisation.ranges." + kv.first.Scalar();
      const Eigen::VectorXd v = r.vector(kv.second, f, 2);
      if (v[0] > v[1]) r.fail(kv.second, f, "expected [lower, upper] with lower <= upper");
      t.generalisation.push_back({kv.first.Scalar(), v[0], v[1]});
    }
  }
}

// uncertainty: {parameter: [lo, hi]}: scene parameters only, each range containing the scene's value, its ends
// admissible scenes.
void read_uncertainty(const Reader& r, const YAML::Node& root, TaskSpec& t) {
  const YAML::Node u = root["uncertainty"];
  if (!u.IsDefined() || u.IsNull()) return;
  if (!u.IsMap()) r.fail(u, "uncertainty", "expected a mapping, found " + r.found(u));
  std::vector<std::string> known = generalisation_parameters(t.scene);
  known.erase(std::remove(known.begin(), known.end(), std::string(kInitialPoleAngle)), known.end());
  r.known_keys(u, "uncertainty", known, "scene parameter");
  for (const auto& kv : u) {
    const std::string f = "uncertainty." + kv.first.Scalar();
    const Eigen::VectorXd v = r.vector(kv.second, f, 2);
    if (!(v[0] < v[1])) r.fail(kv.second, f, "expected [lower, upper] with lower < upper");
    const SceneParameterRef ref = find_scene_parameter(t.scene, kv.first.Scalar());
    const double own = ref.parameter->get(*t.scene.elements[static_cast<std::size_t>(ref.element)]);
    if (own < v[0] || own > v[1])
      r.fail(kv.second, f, "expected a range containing the scene's value " + format_number(own));
    t.uncertainty.push_back({kv.first.Scalar(), v[0], v[1]});
    for (const double end : {v[0], v[1]}) {
      Eigen::VectorXd values = t.scene_values();
      values[static_cast<Eigen::Index>(t.uncertainty.size() - 1)] = end;
      try {
        t.with_scene_values(values);
      } catch (const InputError& e) {
        r.fail(kv.second, f, std::string("expected ends that are admissible scenes: ") + e.what());
      }
    }
  }
}

// A name or a list of names, each one of `known` (with "did you mean" for another).
std::vector<std::string> read_names(const Reader& r, const YAML::Node& parent, const std::string& key,
                                    const std::string& field, const std::vector<std::string>& known) {
  const YAML::Node n = parent[key];
  if (!n.IsDefined() || n.IsNull()) r.fail(parent, field, "expected a name or a list of names, found nothing");
  std::vector<YAML::Node> items;
  if (n.IsScalar()) items.push_back(n);
  else if (n.IsSequence() && n.size() > 0) for (const auto& x : n) items.push_back(x);
  else r.fail(n, field, "expected a name or a non-empty list of names, found " + r.found(n));
  std::vector<std::string> names;
  for (const YAML::Node& x : items) {
    if (!x.IsScalar()) r.fail(x, field, "expected a name, found " + r.found(x));
    if (std::find(known.begin(), known.end(), x.Scalar()) == known.end()) {
      const std::string hint = did_you_mean(x.Scalar(), known);
      r.fail(x, field, "unknown name \"" + x.Scalar() + "\"" + (hint.empty() ? "" : "; " + hint) + " (known: " +
                           join_names(known) + ")");
    }
    names.push_back(x.Scalar());
  }
  return names;
}

std::vector<std::string> controller_template_names(bool with_none) {
  std::vector<std::string> names;
  if (with_none) names.push_back("none");
  for (const controllers::TemplateInfo& t : controllers::template_registry())
    if (t.category == controllers::TemplateCategory::kController) names.push_back(t.name);
  return names;
}

void read_admissible_strategies(const Reader& r, const YAML::Node& root, TaskSpec& t) {
  const YAML::Node n = root["admissible_strategies"];
  if (!n.IsDefined() || n.IsNull()) return;
  if (!n.IsSequence()) r.fail(n, "admissible_strategies", "expected a list of strategies, found " + r.found(n));
  const std::vector<std::string> kinds = {"linear", "arm", "arm_with_objects", "placeholder", "none"};
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string f = "admissible_strategies[" + std::to_string(i) + "]";
    const YAML::Node s = n[i];
    if (!s.IsMap()) r.fail(s, f, "expected a mapping, found " + r.found(s));
    r.known_keys(s, f, {"task_model", "task_controller", "tracking_controller", "why"});
    AdmissibleStrategy a;
    a.task_model = read_names(r, s, "task_model", f + ".task_model", kinds);
    a.task_controller = read_names(r, s, "task_controller", f + ".task_controller", controller_template_names(true));
    a.tracking_controller =
        read_names(r, s, "tracking_controller", f + ".tracking_controller", controller_template_names(false));
    if (s["why"].IsDefined()) a.why = r.string(s, "why", f + ".why");
    t.admissible_strategies.push_back(std::move(a));
  }
}

std::map<std::string, std::pair<double, double>> read_ranges(const Reader& r, const YAML::Node& parent,
                                                              const std::string& key, const std::string& field) {
  std::map<std::string, std::pair<double, double>> out;
  const YAML::Node n = parent[key];
  if (!n.IsDefined() || n.IsNull()) return out;
  if (!n.IsMap()) r.fail(n, field, "expected a mapping {JointName: [lower, upper]}, found " + r.found(n));
  for (const auto& kv : n) {
    const std::string f = field + "." + kv.first.Scalar();
    const Eigen::VectorXd v = r.vector(kv.second, f, 2);
    if (v[0] > v[1]) r.fail(kv.second, f, "expected [lower, upper] with lower <= upper");
    out[kv.first.Scalar()] = {v[0], v[1]};
  }
  return out;
}

void read_initial_set(const Reader& r, const YAML::Node& root, TaskSpec& t) {
  const YAML::Node n = root["initial_set"];
  if (!n.IsDefined() || n.IsNull()) return;
  if (!n.IsMap()) r.fail(n, "initial_set", "expected a mapping, found " + r.found(n));
  r.known_keys(n, "initial_set", {"arm_position", "arm_velocity", "joints", "joint_velocities"});
  InitialSetSpec& s = t.initial_set;
  s.arm_position = r.number_or(n, "arm_position", "initial_set.arm_position", s.arm_position, false, true);
  s.arm_velocity = r.number_or(n, "arm_velocity", "initial_set.arm_velocity", s.arm_velocity, false, true);
  s.joints = read_ranges(r, n, "joints", "initial_set.joints");
  s.joint_velocities = read_ranges(r, n, "joint_velocities", "initial_set.joint_velocities");
}

std::vector<std::string> registered_obligation_names() {
  std::vector<std::string> names;
  for (const ObligationProcedure* p : obligation_registry()) names.push_back(p->name());
  return names;
}

// A sampled claim's settings must allow a bound that says something (verify::kMaxCertifiedEpsilon).
void require_informative_bound(const Reader& r, const YAML::Node& node, const std::string& field,
                               const ObligationSettings& s) {
  const double beta = 1.0 - s.confidence;
  const double epsilon = verify::sample_bound_epsilon(static_cast<std::size_t>(s.samples), beta);
  if (epsilon < verify::kMaxCertifiedEpsilon) return;
  r.fail(node, field, std::to_string(s.samples) + " samples at confidence " + format_number(s.confidence) +
                          " bound the violation probability only by epsilon = ln(1/beta)/N = " +
                          format_number(epsilon) + " >= " + format_number(verify::kMaxCertifiedEpsilon) +
                          ", which says nothing: ask for at least " +
                          std::to_string(static_cast<std::size_t>(std::floor(std::log(1.0 / beta))) + 1) +
                          " samples or a lower confidence");
}

void read_obligations(const Reader& r, const YAML::Node& root, TaskSpec& t) {
  const YAML::Node o = root["obligations"];
  if (!o.IsDefined() || o.IsNull()) return;
  if (!o.IsMap()) r.fail(o, "obligations", "expected a mapping, found " + r.found(o));
  r.known_keys(o, "obligations", registered_obligation_names(), "obligation");
  for (const auto& kv : o) {
    const std::string name = kv.first.Scalar(), f = "obligations." + name;
    const ObligationProcedure* procedure = find_obligation(name);
    if (kv.second.IsNull()) {
      t.obligations[name] = procedure->defaults(t);
      continue;
    }
    if (!kv.second.IsMap()) r.fail(kv.second, f, "expected a mapping, found " + r.found(kv.second));
    std::vector<std::string> keys = {"samples", "confidence"};
    if (procedure->has_horizon()) keys.push_back("horizon");
    if (procedure->has_tolerance()) keys.push_back("tolerance");
    r.known_keys(kv.second, f, keys);
    ObligationSettings s = procedure->defaults(t);
    s.samples = static_cast<int>(r.count_or(kv.second, "samples", f + ".samples", static_cast<std::size_t>(s.samples)));
    if (const YAML::Node c = kv.second["confidence"]; c.IsDefined() && !c.IsNull()) {
      try {
        s.confidence = 1.0 - verify::beta_from_confidence(r.number(c, f + ".confidence"), "confidence");
      } catch (const InputError& e) {
        r.fail(c, f + ".confidence", std::string(e.what()).substr(std::string("confidence: ").size()));
      }
    }
    s.horizon = r.number_or(kv.second, "horizon", f + ".horizon", s.horizon, true);
    if (s.horizon * t.control_rate > kMaxControlTicks)
      r.fail(kv.second["horizon"], f + ".horizon", format_number(s.horizon) + " s at " + format_number(t.control_rate) +
                                                       " Hz is more than " + format_number(kMaxControlTicks) +
                                                       " control ticks (the documented maximum run length)");
    if (procedure->has_tolerance())
      s.tolerance = r.number_or(kv.second, "tolerance", f + ".tolerance", s.tolerance, true);
    if (procedure->sampled()) require_informative_bound(r, kv.second, f, s);
    t.obligations[name] = s;
  }
}

}  // namespace

bool AdmissibleStrategy::admits(const std::string& task_model_kind, const std::string& task_controller_name,
                                const std::string& tracking_controller_name) const {
  const auto in = [](const std::vector<std::string>& v, const std::string& x) {
    return std::find(v.begin(), v.end(), x) != v.end();
  };
  return in(task_model, task_model_kind.empty() ? "none" : task_model_kind) &&
         in(task_controller, task_controller_name.empty() ? "none" : task_controller_name) &&
         in(tracking_controller, tracking_controller_name);
}

models::PlantSpec TaskSpec::plant_spec() const {
  models::PlantSpec spec;
  spec.arm = robot;
  spec.scene = scene;
  // The executor's integrator: the explicit Heun rule at one step per control period (2 realizations per tick).
  // On the 10 s balance run it stays within 8e-6 rad (pole), 1.6e-5 rad (arm) and 3.5e-6 m (end effector) of
  // RungeKuttaMerson at 1e-8, for about half its CPU time (benchmarks/RESULTS.md, "Executor").
  spec.options.integrator = models::PlantOptions::Integrator::kExplicitHeun;
  spec.options.fixed_step = control_period();
  if (scene.stiff()) {
    // A stiff scene (the door's regularised dry friction: slope k_df / qd0 = 3000 N m s/rad on ~0.1 kg m^2) is
    // unstable under the explicit rules at the control period: Simbody's error-controlled RungeKutta3, its steps
    // bounded by the period so that no tick is crossed (PlantOptions).
    spec.options.integrator = models::PlantOptions::Integrator::kRungeKutta3;
    spec.options.fixed_step = 0.0;
    spec.options.max_step = control_period();
    spec.options.integrator_accuracy = kStiffSceneAccuracy;
  }
  return spec;
}

Eigen::VectorXd TaskSpec::scene_values() const {
  Eigen::VectorXd v(static_cast<Eigen::Index>(uncertainty.size()));
  for (std::size_t i = 0; i < uncertainty.size(); ++i) {
    const SceneParameterRef ref = find_scene_parameter(scene, uncertainty[i].parameter);
    require(ref.element >= 0, source + ": uncertainty." + uncertainty[i].parameter + ": no such scene parameter");
    v[static_cast<Eigen::Index>(i)] = ref.parameter->get(*scene.elements[static_cast<std::size_t>(ref.element)]);
  }
  return v;
}

TaskSpec TaskSpec::with_scene_values(const Eigen::VectorXd& values) const {
  if (values.size() != static_cast<Eigen::Index>(uncertainty.size()))
    throw InputError(source + ": expected " + std::to_string(uncertainty.size()) + " uncertain scene values, found " +
                     std::to_string(values.size()));
  TaskSpec t = *this;
  for (std::size_t i = 0; i < uncertainty.size(); ++i) {
    const SceneParameterRef ref = find_scene_parameter(t.scene, uncertainty[i].parameter);
    require(ref.element >= 0, source + ": uncertainty." + uncertainty[i].parameter + ": no such scene parameter");
    auto& slot = t.scene.elements[static_cast<std::size_t>(ref.element)];
    std::shared_ptr<models::SceneElement> e = slot->clone();
    ref.parameter->set(*e, values[static_cast<Eigen::Index>(i)]);
    slot = e;
  }
  for (const auto& e : t.scene.elements) e->validate();
  return t;
}

void TaskSpec::apply_initial_state(models::Plant& plant) const {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(plant.nq());
  const Eigen::VectorXd arm = arm_at_start  ? plant.start_arm_configuration()
                              : arm_at_home ? models::home_configuration(robot)
                                            : initial_arm;
  require(arm.size() == plant.n_arm(), source + ": field \"initial_state.arm\": expected " +
                                           std::to_string(plant.n_arm()) + " joint angles, found " +
                                           std::to_string(arm.size()));
  q.head(plant.n_arm()) = arm;
  for (const auto& [name, value] : initial_joints) {
    try {
      q[plant.joint_index(name)] = value;
    } catch (const InputError& e) {
      throw InputError(source + ": field \"initial_state.joints." + name + "\": " + e.what());
    }
  }
  plant.set_time(0.0);
  plant.set_q(q);
  plant.set_qdot(Eigen::VectorXd::Zero(plant.nq()));
}

void TaskSpec::initial_box(const models::Plant& plant, Eigen::VectorXd& lower, Eigen::VectorXd& upper) const {
  models::Plant p(plant.spec());
  apply_initial_state(p);
  const int nq = p.nq(), n_arm = p.n_arm();
  const Eigen::VectorXd q0 = p.q();
  lower.resize(2 * nq);
  upper.resize(2 * nq);
  lower.head(n_arm) = q0.head(n_arm).array() - initial_set.arm_position;
  upper.head(n_arm) = q0.head(n_arm).array() + initial_set.arm_position;
  lower.segment(nq, n_arm).setConstant(-initial_set.arm_velocity);
  upper.segment(nq, n_arm).setConstant(initial_set.arm_velocity);
  for (int j = n_arm; j < nq; ++j) {
    const double half = q0[j] != 0.0 ? std::abs(q0[j]) : 0.01;
    lower[j] = -half;
    upper[j] = half;
    lower[nq + j] = -0.01;
    upper[nq + j] = 0.01;
  }
  auto object_joint = [&](const std::string& name, const std::string& field) {
    int j = -1;
    try {
      j = p.joint_index(name);
    } catch (const InputError& e) {
      throw InputError(source + ": field \"" + field + "\": " + e.what());
    }
    if (j < n_arm) throw InputError(source + ": field \"" + field + "\": " + name +
                                    " is an arm joint (arm ranges are arm_position and arm_velocity)");
    return j;
  };
  for (const auto& [name, range] : initial_set.joints) {
    const int j = object_joint(name, "initial_set.joints." + name);
    lower[j] = range.first;
    upper[j] = range.second;
  }
  for (const auto& [name, range] : initial_set.joint_velocities) {
    const int j = object_joint(name, "initial_set.joint_velocities." + name);
    lower[nq + j] = range.first;
    upper[nq + j] = range.second;
  }
}

namespace {

// An obstacle overlapping the arm where it starts is bad input (issue 10), found on the task's own plant.
void check_scene_clear_of_start(const TaskSpec& t) {
  const bool obstacles = std::any_of(t.scene.elements.begin(), t.scene.elements.end(),
                                     [](const auto& e) { return !e->collision_obstacles().empty(); });
  if (!obstacles) return;
  models::Plant plant(t.plant_spec());
  t.apply_initial_state(plant);
  if (const auto o = geometry::start_overlap(plant))
    throw InputError(t.source + ": field \"" + o->field + "\": " + o->what);
}

}  // namespace

TaskSpec load_task_spec(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path + ": cannot read the task file");
  } catch (const YAML::Exception& e) {
    throw InputError(path + ": line " + std::to_string(e.mark.line + 1) + ", column " +
                     std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  const Reader r(path);
  if (!root.IsMap()) r.fail(root, "(top level)", "expected a mapping, found " + r.found(root));
  r.known_keys(root, "", {"name", "description", "robot", "scene", "initial_state", "control_rate", "duration",
                          "success", "generalisation", "uncertainty", "initial_set", "obligations",
                          "admissible_strategies"});
  TaskSpec t;
  t.source = path;
  t.sha256 = verify::canonical_sha256(read_text_file(path));
  t.name = r.string(root, "name", "name");
  t.description = r.string(root, "description", "description");
  const std::string robot = r.string(root, "robot", "robot");
  try {
    t.robot = models::arm_type_from_name(robot);
  } catch (const InputError& e) {
    r.fail(root["robot"], "robot", e.what());
  }
  t.control_rate = r.number_or(root, "control_rate", "control_rate", t.control_rate, true);
  if (t.control_rate > kMaxControlRate)
    r.fail(root["control_rate"], "control_rate", "expected at most " + format_number(kMaxControlRate) + " Hz, found " +
                                                     r.found(root["control_rate"]));
  t.duration = r.number_or(root, "duration", "duration", t.duration, true);
  if (t.duration * t.control_rate > kMaxControlTicks)
    r.fail(root["duration"].IsDefined() ? root["duration"] : root, "duration",
           format_number(t.duration) + " s at " + format_number(t.control_rate) + " Hz is more than " +
               format_number(kMaxControlTicks) + " control ticks (the documented maximum run length)");
  read_scene(r, root, t);
  read_initial_state(r, root, t);
  read_success(r, root, t);
  read_generalisation(r, root, t);
  read_uncertainty(r, root, t);
  read_initial_set(r, root, t);
  read_obligations(r, root, t);
  read_admissible_strategies(r, root, t);
  check_scene_clear_of_start(t);
  return t;
}

}  // namespace mcv::exec

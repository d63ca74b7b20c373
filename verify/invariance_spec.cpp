#include "verify/invariance_spec.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <set>

#include "core/error.h"
#include "core/format.h"
#include "core/rng.h"
#include "core/stopwatch.h"
#include "core/suggest.h"
#include "lang/interval.h"

namespace mcv::verify {

const char* const kConditionInitial = "phi <= 0 on the initial set";
const char* const kConditionUnsafe = "phi > 0 on the unsafe set";
const char* const kConditionInvariance = "invariance of {phi <= 0} along trajectories";
const char* const kConditionReach = "reaching the unsafe set";

static_assert(kDefaultRegionGrowth == 4.0, "kRegionDefaultHalfspace states the growth factor");
const char* const kRegionGiven = "given: the spec's \"region\"";
const char* const kRegionDefaultBounded =
    "default for an unsafe set without half-spaces: the bounding box of the initial set and of the unsafe set's "
    "sampled region";
const char* const kRegionDefaultHalfspace =
    "default for an unsafe set with half-spaces: the initial set's bounding box grown 4 times about its centre c, "
    "joined with that box centred on each half-space boundary's point nearest c and with the sampled boxes of the "
    "bounded members";

namespace {

// The compiled model shared (read-only) by every clone of the loop.
struct CompiledModel {
  int n = 0, m = 0;
  TimeModel time_model = TimeModel::kContinuous;
  double period = 0.0;
  lang::ExpressionSet f, k;           // f over [x, u], k over x
  lang::ExpressionSet dfdx, dfdu;     // column-major n x n and n x m, over [x, u]
  lang::ExpressionSet dkdx;           // column-major m x n, over x
};

class ExpressionLoop final : public ClosedLoop {
 public:
  explicit ExpressionLoop(std::shared_ptr<const CompiledModel> model)
      : M_(std::move(model)),
        v_(static_cast<std::size_t>(M_->n + M_->m)),
        Bu_(static_cast<std::size_t>(M_->n * M_->m)),
        Kx_(static_cast<std::size_t>(M_->m * M_->n)) {}
  TimeModel time_model() const override { return M_->time_model; }
  int state_dimension() const override { return M_->n; }
  int input_dimension() const override { return M_->time_model == TimeModel::kSampledData ? M_->m : 0; }
  double period() const override { return M_->period; }
  void rhs(double, const double* x, const double* u, double* xdot) override {
    load(x, u);
    M_->f.eval(v_.data(), xdot);
  }
  void control(double, const double* x, double* u) override {
    if (M_->m > 0) M_->k.eval(x, u);
  }
  void step(double, const double* x, double* x_next) override {
    load(x, nullptr);
    M_->f.eval(v_.data(), x_next);
  }
  bool has_jacobian() const override { return M_->time_model != TimeModel::kDiscrete; }
  void jacobian(double, const double* x, const double* u, double* J) override {
    load(x, u);
    M_->dfdx.eval(v_.data(), J);
    if (M_->time_model != TimeModel::kContinuous || M_->m == 0) return;
    // Continuous feedback: dF/dx = df/dx + df/du dk/dx.
    M_->dfdu.eval(v_.data(), Bu_.data());
    M_->dkdx.eval(x, Kx_.data());
    Eigen::Map<Eigen::MatrixXd>(J, M_->n, M_->n).noalias() +=
        Eigen::Map<const Eigen::MatrixXd>(Bu_.data(), M_->n, M_->m) *
        Eigen::Map<const Eigen::MatrixXd>(Kx_.data(), M_->m, M_->n);
  }
  // "dynamics \"v\" at [p = 2.5, v = 0.1, u = 1]: sqrt(2 - p) = nan: square root of a negative number (...)"
  std::string explain_nonfinite(double, const double* x, const double* u) override {
    load(x, u);
    const std::vector<std::string>& names = M_->f.variables();
    std::string at = " at [";
    for (std::size_t i = 0; i < v_.size(); ++i) at += (i ? ", " : "") + names[i] + " = " + format_number(v_[i], 10);
    at += "]";
    const bool held = M_->time_model == TimeModel::kSampledData && u != nullptr;
    for (int i = 0; !held && i < M_->m; ++i) {
      const std::string why = M_->k[static_cast<std::size_t>(i)].explain_nonfinite(x);
      if (!why.empty()) return "controller \"" + names[static_cast<std::size_t>(M_->n + i)] + "\"" + at + ": " + why;
    }
    for (int i = 0; i < M_->n; ++i) {
      const std::string why = M_->f[static_cast<std::size_t>(i)].explain_nonfinite(v_.data());
      if (!why.empty()) return "dynamics \"" + names[static_cast<std::size_t>(i)] + "\"" + at + ": " + why;
    }
    return "";
  }
  std::unique_ptr<ClosedLoop> clone() const override { return std::make_unique<ExpressionLoop>(M_); }
  std::string name() const override { return "invariance spec loop"; }

 private:
  // v = [x, u] with u the held input (sampled-data) or k(x) (continuous feedback and discrete loops).
  void load(const double* x, const double* u) {
    std::copy(x, x + M_->n, v_.begin());
    if (M_->m == 0) return;
    if (M_->time_model == TimeModel::kSampledData && u != nullptr) std::copy(u, u + M_->m, v_.begin() + M_->n);
    else M_->k.eval(x, v_.data() + M_->n);
  }

  std::shared_ptr<const CompiledModel> M_;
  std::vector<double> v_, Bu_, Kx_;
};

std::string F(const std::string& where, const std::string& path) { return where + ": field \"" + path + "\""; }

const Json& member(const Json& obj, const std::string& key, const std::string& where, const std::string& path) {
  auto it = obj.find(key);
  if (it == obj.end()) throw InputError(F(where, path.empty() ? key : path + "." + key) + ": missing");
  return *it;
}

void require_object(const Json& j, const std::string& where, const std::string& path) {
  if (!j.is_object()) throw InputError(F(where, path) + ": expected an object, found " + j.type_name());
}

// `spec.json: field "confidnce": unknown field; did you mean "confidence"? (known: ...)`
void reject_unknown(const Json& obj, const std::vector<std::string>& known, const std::string& where,
                    const std::string& path) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    if (std::find(known.begin(), known.end(), it.key()) != known.end()) continue;
    const std::string hint = did_you_mean(it.key(), known);
    throw InputError(F(where, path.empty() ? it.key() : path + "." + it.key()) + ": unknown field" +
                     (hint.empty() ? "" : "; " + hint) + " (known: " + join_names(known) + ")");
  }
}

std::string describe(const Json& v) {
  if (v.is_null()) return "null";
  if (v.is_string()) return "a string (\"" + v.get<std::string>() + "\")";
  return std::string("a ") + v.type_name();
}

double finite_number(const Json& v, const std::string& where, const std::string& path) {
  if (!v.is_number()) throw InputError(F(where, path) + ": " + describe(v) + ", expected a finite number");
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw InputError(F(where, path) + ": not finite, expected a finite number");
  return x;
}

// A count in [1, kMaxSampleCount]: a JSON integer, or a number with an integral value (1e3).
std::size_t sample_count(const Json& v, const std::string& where, const std::string& path) {
  const std::string expected = "expected an integer from 1 to " + std::to_string(kMaxSampleCount) +
                               " (the documented maximum sample count, verify/sampling.h)";
  if (!v.is_number()) throw InputError(F(where, path) + ": " + describe(v) + ", " + expected);
  const double x = v.get<double>();
  if (!(x >= 1.0 && x <= static_cast<double>(kMaxSampleCount)) || x != std::floor(x))
    throw InputError(F(where, path) + ": " + v.dump() + ", " + expected);
  return static_cast<std::size_t>(x);
}

// beta from "confidence" (1 - beta) or "beta": exactly one of them.
double parse_beta(const Json& j, const std::string& where) {
  if (j.contains("confidence") == j.contains("beta"))
    throw InputError(F(where, "confidence") + (j.contains("beta") ? ": give either \"confidence\" (1 - beta) or \"beta\", not both"
                                                                  : ": missing (1 - beta, e.g. 0.999999; or give \"beta\")"));
  if (j.contains("beta")) return checked_beta(finite_number(j["beta"], where, "beta"), F(where, "beta"));
  return beta_from_confidence(finite_number(j["confidence"], where, "confidence"), F(where, "confidence"));
}

Eigen::VectorXd finite_vector(const Json& v, int n, const std::string& where, const std::string& path) {
  if (!v.is_array()) throw InputError(F(where, path) + ": " + describe(v) + ", expected a list of " + std::to_string(n) + " numbers");
  if (static_cast<int>(v.size()) != n)
    throw InputError(F(where, path) + ": has " + std::to_string(v.size()) + " entries, expected " + std::to_string(n) +
                     " (one per state)");
  Eigen::VectorXd x(n);
  for (int i = 0; i < n; ++i) {
    const Json& e = v[static_cast<std::size_t>(i)];
    if (!e.is_number() || !std::isfinite(e.get<double>()))
      throw InputError(F(where, path) + ": entry " + std::to_string(i) + " is " +
                       (e.is_number() ? std::string("not finite") : describe(e)) + ", expected a finite number");
    x[i] = e.get<double>();
  }
  return x;
}

std::vector<std::string> name_list(const Json& v, const std::string& where, const std::string& path, bool allow_empty) {
  if (!v.is_array()) throw InputError(F(where, path) + ": " + describe(v) + ", expected a list of names");
  if (!allow_empty && v.empty()) throw InputError(F(where, path) + ": expected at least one name");
  std::vector<std::string> names;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_string())
      throw InputError(F(where, path) + ": entry " + std::to_string(i) + " is " + describe(v[i]) + ", expected a name");
    const std::string s = v[i].get<std::string>();
    const bool ident = !s.empty() && (std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_') &&
                       std::all_of(s.begin(), s.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
    if (!ident) throw InputError(F(where, path) + ": \"" + s + "\" is not an identifier");
    if (std::find(names.begin(), names.end(), s) != names.end())
      throw InputError(F(where, path) + ": \"" + s + "\" appears twice");
    names.push_back(s);
  }
  return names;
}

// An axis-aligned box [lower, upper].
struct SamplingBox {
  Eigen::VectorXd lower, upper;
};

SamplingBox bounding_box_of(const Set& s) {
  SamplingBox b;
  s.bounding_box(b.lower, b.upper);
  return b;
}

void join(SamplingBox* hull, const SamplingBox& b) {
  hull->lower = hull->lower.cwiseMin(b.lower);
  hull->upper = hull->upper.cwiseMax(b.upper);
}

// {normal . x >= offset}.
struct Plane {
  Eigen::VectorXd normal;
  double offset = 0.0;
};

Plane parse_plane(const Json& j, int n, const std::string& where, const std::string& path) {
  Plane p;
  p.normal = finite_vector(member(j, "normal", where, path), n, where, path + ".normal");
  if (!(p.normal.norm() > 0.0)) throw InputError(F(where, path + ".normal") + ": must not be the zero vector");
  p.offset = finite_number(member(j, "offset", where, path), where, path + ".offset");
  return p;
}

// A half-space, sampled on its near side within `box` (the region).
std::unique_ptr<Set> parse_halfspace(const Json& j, int n, const std::string& where, const std::string& path,
                                     const SamplingBox* box) {
  if (box == nullptr)
    throw InputError(F(where, path + ".type") + ": a half-space is allowed only in unsafe_set, outside complements "
                                                "(its complement is the half-space with the opposite normal)");
  reject_unknown(j, {"type", "normal", "offset", "band"}, where, path);
  const Plane p = parse_plane(j, n, where, path);
  double band = kDefaultHalfspaceBand * (box->upper - box->lower).maxCoeff();
  if (j.contains("band")) {
    band = finite_number(j["band"], where, path + ".band");
    if (!(band > 0.0)) throw InputError(F(where, path + ".band") + ": must be > 0");
  }
  try {
    return make_halfspace(p.normal, p.offset, band, box->lower, box->upper);
  } catch (const InputError& e) {
    throw InputError(F(where, path) + ": " + e.what() + " (the region)");
  }
}

// `halfspace_box`: where half-spaces are sampled (the region); null where half-spaces are not allowed.
std::unique_ptr<Set> parse_set(const Json& j, int n, const std::string& where, const std::string& path,
                               bool allow_complement, const SamplingBox* halfspace_box = nullptr) {
  require_object(j, where, path);
  const Json& type_j = member(j, "type", where, path);
  if (!type_j.is_string()) throw InputError(F(where, path + ".type") + ": " + describe(type_j) + ", expected \"box\", \"ball\", \"union\" or \"halfspace\"");
  const std::string type = type_j.get<std::string>();
  if (type == "halfspace") return parse_halfspace(j, n, where, path, halfspace_box);
  bool complement = false;
  if (j.contains("complement")) {
    if (!j["complement"].is_boolean()) throw InputError(F(where, path + ".complement") + ": expected true or false");
    complement = j["complement"].get<bool>();
    if (complement && !allow_complement)
      throw InputError(F(where, path + ".complement") + ": not allowed here (the set must be bounded)");
  }
  std::unique_ptr<Set> s;
  double default_band = 1.0;
  if (type == "box") {
    reject_unknown(j, {"type", "lower", "upper", "complement", "band"}, where, path);
    const Eigen::VectorXd lo = finite_vector(member(j, "lower", where, path), n, where, path + ".lower");
    const Eigen::VectorXd hi = finite_vector(member(j, "upper", where, path), n, where, path + ".upper");
    for (int i = 0; i < n; ++i)
      if (lo[i] > hi[i])
        throw InputError(F(where, path) + ": empty box: lower[" + std::to_string(i) + "] = " + std::to_string(lo[i]) +
                         " > upper[" + std::to_string(i) + "] = " + std::to_string(hi[i]));
    s = make_box(lo, hi);
    const double edge = (hi - lo).maxCoeff();
    default_band = edge > 0.0 ? 0.5 * edge : 1.0;
  } else if (type == "ball") {
    reject_unknown(j, {"type", "center", "radius", "complement", "band"}, where, path);
    const Eigen::VectorXd c = finite_vector(member(j, "center", where, path), n, where, path + ".center");
    const double r = finite_number(member(j, "radius", where, path), where, path + ".radius");
    if (!(r > 0.0)) throw InputError(F(where, path + ".radius") + ": empty ball: radius " + std::to_string(r) + " must be > 0");
    s = make_ball(c, r);
    default_band = r;
  } else if (type == "union") {
    reject_unknown(j, {"type", "sets", "complement", "band"}, where, path);
    const Json& sets = member(j, "sets", where, path);
    if (!sets.is_array() || sets.empty()) throw InputError(F(where, path + ".sets") + ": expected a non-empty list of sets");
    std::vector<std::unique_ptr<Set>> parts;
    for (std::size_t i = 0; i < sets.size(); ++i)
      parts.push_back(parse_set(sets[i], n, where, path + ".sets[" + std::to_string(i) + "]", allow_complement && !complement,
                                complement ? nullptr : halfspace_box));
    s = make_union(std::move(parts));
    Eigen::VectorXd lo, hi;
    s->bounding_box(lo, hi);
    default_band = 0.5 * (hi - lo).maxCoeff();
  } else {
    const std::string hint = did_you_mean(type, {"box", "ball", "union", "halfspace"});
    throw InputError(F(where, path + ".type") + ": unknown set type \"" + type + "\"" + (hint.empty() ? "" : "; " + hint) +
                     " (expected box, ball, union or halfspace)");
  }
  if (j.contains("band") && !complement) throw InputError(F(where, path + ".band") + ": only meaningful with \"complement\": true");
  if (!complement) return s;
  double band = default_band;
  if (j.contains("band")) {
    band = finite_number(j["band"], where, path + ".band");
    if (!(band > 0.0)) throw InputError(F(where, path + ".band") + ": must be > 0");
  }
  return make_complement(std::move(s), band);
}

bool is_type(const Json& j, const char* type) {
  return j.is_object() && j.contains("type") && j["type"].is_string() && j["type"].get<std::string>() == type;
}

bool is_complement(const Json& j) {
  return j.contains("complement") && j["complement"].is_boolean() && j["complement"].get<bool>();
}

bool contains_halfspace(const Json& j) {
  if (is_type(j, "halfspace")) return true;
  if (!is_type(j, "union") || !j.contains("sets") || !j["sets"].is_array()) return false;
  return std::any_of(j["sets"].begin(), j["sets"].end(), [](const Json& m) { return contains_halfspace(m); });
}

// The half-space boundaries of an unsafe set and the sampled boxes of its bounded members.
void unbounded_parts(const Json& j, int n, const std::string& where, const std::string& path,
                     std::vector<Plane>* planes, std::vector<SamplingBox>* boxes) {
  if (is_type(j, "halfspace")) {
    planes->push_back(parse_plane(j, n, where, path));
  } else if (is_type(j, "union") && !is_complement(j) && j.contains("sets") && j["sets"].is_array()) {
    for (std::size_t i = 0; i < j["sets"].size(); ++i)
      unbounded_parts(j["sets"][i], n, where, path + ".sets[" + std::to_string(i) + "]", planes, boxes);
  } else {
    boxes->push_back(bounding_box_of(*parse_set(j, n, where, path, true)));
  }
}

// The default region for an unsafe set with half-spaces (the rule in the header).
SamplingBox halfspace_default_region(const Set& initial, const std::vector<Plane>& planes,
                                     const std::vector<SamplingBox>& bounded_parts) {
  const SamplingBox b0 = bounding_box_of(initial);
  const Eigen::VectorXd c = 0.5 * (b0.lower + b0.upper);
  Eigen::VectorXd h = kDefaultRegionGrowth * 0.5 * (b0.upper - b0.lower);
  const double widest = h.maxCoeff() > 0.0 ? h.maxCoeff() : 1.0;
  for (Eigen::Index i = 0; i < h.size(); ++i)
    if (h[i] == 0.0) h[i] = widest;
  SamplingBox region{c - h, c + h};
  for (const Plane& p : planes) {
    const Eigen::VectorXd nearest = c + ((p.offset - p.normal.dot(c)) / p.normal.squaredNorm()) * p.normal;
    join(&region, SamplingBox{nearest - h, nearest + h});
  }
  for (const SamplingBox& b : bounded_parts) join(&region, b);
  return region;
}

// Sets initial_set, unsafe_set, region and region_rule.
void parse_sets(const Json& j, int n, const std::string& where, InvarianceSpec* s) {
  s->initial_set = parse_set(member(j, "initial_set", where, ""), n, where, "initial_set", false);
  const Json& unsafe = member(j, "unsafe_set", where, "");
  if (j.contains("region")) {
    s->region = parse_set(j["region"], n, where, "region", false);
    s->region_rule = kRegionGiven;
  }
  if (!contains_halfspace(unsafe)) {
    s->unsafe_set = parse_set(unsafe, n, where, "unsafe_set", true);
    if (s->region) return;
    SamplingBox b = bounding_box_of(*s->initial_set);
    join(&b, bounding_box_of(*s->unsafe_set));
    s->region = make_box(b.lower, b.upper);
    s->region_rule = kRegionDefaultBounded;
    return;
  }
  if (!s->region) {
    std::vector<Plane> planes;
    std::vector<SamplingBox> parts;
    unbounded_parts(unsafe, n, where, "unsafe_set", &planes, &parts);
    const SamplingBox b = halfspace_default_region(*s->initial_set, planes, parts);
    s->region = make_box(b.lower, b.upper);
    s->region_rule = kRegionDefaultHalfspace;
  }
  const SamplingBox box = bounding_box_of(*s->region);
  s->unsafe_set = parse_set(unsafe, n, where, "unsafe_set", true, &box);
}

LevelSetCoverOptions parse_cover_options(const Json& c, const std::string& where) {
  require_object(c, where, "cover");
  reject_unknown(c, {"max_boxes", "max_depth"}, where, "cover");
  LevelSetCoverOptions o;
  auto positive_integer = [&](const char* key) -> long long {
    const Json& v = c[key];
    if (!v.is_number_integer() || v.get<long long>() < 1)
      throw InputError(F(where, std::string("cover.") + key) + ": " + describe(v) + ", expected an integer >= 1");
    return v.get<long long>();
  };
  if (c.contains("max_boxes")) o.max_boxes = static_cast<std::size_t>(positive_integer("max_boxes"));
  if (o.max_boxes > kMaxCoverBoxes)
    throw InputError(F(where, "cover.max_boxes") + ": " + std::to_string(o.max_boxes) + " is more than " +
                     std::to_string(kMaxCoverBoxes) + " (the documented maximum, verify/invariance_spec.h)");
  if (c.contains("max_depth")) o.max_depth = static_cast<int>(std::min<long long>(positive_integer("max_depth"), 10000));
  return o;
}

lang::ExpressionSet expressions_for(const Json& obj, const std::vector<std::string>& keys,
                                    const std::vector<std::string>& vars, const std::string& where,
                                    const std::string& path, const char* per) {
  require_object(obj, where, path);
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    if (std::find(keys.begin(), keys.end(), it.key()) != keys.end()) continue;
    const std::string hint = did_you_mean(it.key(), keys);
    throw InputError(F(where, path + "." + it.key()) + ": \"" + it.key() + "\" is not " + per +
                     (hint.empty() ? "" : "; " + hint) + " (" + join_names(keys) + ")");
  }
  lang::ExpressionSet set;
  for (const std::string& k : keys) {
    const Json& e = member(obj, k, where, path);
    if (!e.is_string()) throw InputError(F(where, path + "." + k) + ": " + describe(e) + ", expected an expression string");
    set.add(lang::Expression::parse(e.get<std::string>(), vars, F(where, path + "." + k)));
  }
  return set;
}

}  // namespace

std::unique_ptr<ClosedLoop> InvarianceSpec::closed_loop() const {
  auto M = std::make_shared<CompiledModel>();
  M->n = static_cast<int>(states.size());
  M->m = static_cast<int>(inputs.size());
  M->time_model = discrete ? TimeModel::kDiscrete : (period > 0.0 ? TimeModel::kSampledData : TimeModel::kContinuous);
  M->period = period;
  M->f = dynamics;
  M->k = controller;
  if (!discrete) {
    for (int j = 0; j < M->n; ++j)
      for (int i = 0; i < M->n; ++i) M->dfdx.add(dynamics[static_cast<std::size_t>(i)].derivative(static_cast<std::size_t>(j)));
    for (int j = 0; j < M->m; ++j)
      for (int i = 0; i < M->n; ++i)
        M->dfdu.add(dynamics[static_cast<std::size_t>(i)].derivative(static_cast<std::size_t>(M->n + j)));
    for (int j = 0; j < M->n; ++j)
      for (int i = 0; i < M->m; ++i) M->dkdx.add(controller[static_cast<std::size_t>(i)].derivative(static_cast<std::size_t>(j)));
  }
  return std::make_unique<ExpressionLoop>(std::move(M));
}

ScalarFunction scalar_function(const lang::Expression& e) {
  auto value = std::make_shared<lang::Expression>(e);
  auto grad = std::make_shared<lang::ExpressionSet>();
  for (std::size_t i = 0; i < e.variables().size(); ++i) grad->add(e.derivative(i));
  ScalarFunction f;
  f.dimension = static_cast<int>(e.variables().size());
  f.value = [value](const double* x) { return value->eval(x); };
  f.gradient = [grad](const double* x, double* g) { grad->eval(x, g); };
  f.range = [value](const double* lo, const double* hi) {
    std::vector<lang::Interval> box(value->variables().size());
    for (std::size_t i = 0; i < box.size(); ++i) box[i] = lang::Interval{lo[i], hi[i]};
    const lang::Interval r = lang::eval_interval(*value, box);
    return Range{r.lo, r.hi};
  };
  return f;
}

ScalarFunction InvarianceSpec::phi() const { return scalar_function(safety_index); }

InvarianceSpec parse_invariance_spec(const Json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where + ": expected a JSON object, found " + j.type_name());
  reject_unknown(j,
                 {"states", "inputs", "dynamics", "discrete", "period", "controller", "safety_index", "initial_set",
                  "unsafe_set", "horizon", "samples", "confidence", "beta", "seed", "region", "delta", "boundary_fraction",
                  "tolerance", "integrator", "cover"},
                 where, "");
  InvarianceSpec s;
  s.states = name_list(member(j, "states", where, ""), where, "states", false);
  if (j.contains("inputs")) s.inputs = name_list(j["inputs"], where, "inputs", true);
  for (const std::string& u : s.inputs)
    if (std::find(s.states.begin(), s.states.end(), u) != s.states.end())
      throw InputError(F(where, "inputs") + ": \"" + u + "\" is also a state");
  const int n = static_cast<int>(s.states.size());
  if (j.contains("discrete")) {
    if (!j["discrete"].is_boolean()) throw InputError(F(where, "discrete") + ": " + describe(j["discrete"]) + ", expected true or false");
    s.discrete = j["discrete"].get<bool>();
  }
  if (j.contains("period")) {
    s.period = finite_number(j["period"], where, "period");
    if (!(s.period > 0.0)) throw InputError(F(where, "period") + ": must be > 0");
  } else if (s.discrete) {
    s.period = 1.0;
  }
  std::vector<std::string> vars = s.states;
  vars.insert(vars.end(), s.inputs.begin(), s.inputs.end());
  s.dynamics = expressions_for(member(j, "dynamics", where, ""), s.states, vars, where, "dynamics", "a state");
  if (!s.inputs.empty()) {
    s.controller = expressions_for(member(j, "controller", where, ""), s.inputs, s.states, where, "controller", "an input");
  } else if (j.contains("controller")) {
    s.controller = expressions_for(j["controller"], s.inputs, s.states, where, "controller", "an input");
  }
  const Json& phi = member(j, "safety_index", where, "");
  if (!phi.is_string()) throw InputError(F(where, "safety_index") + ": " + describe(phi) + ", expected an expression string");
  s.safety_index = lang::Expression::parse(phi.get<std::string>(), s.states, F(where, "safety_index"));
  parse_sets(j, n, where, &s);
  s.horizon = finite_number(member(j, "horizon", where, ""), where, "horizon");
  if (!(s.horizon > 0.0)) throw InputError(F(where, "horizon") + ": must be > 0");
  if (s.discrete && s.horizon < s.period) throw InputError(F(where, "horizon") + ": shorter than one step (period)");
  if (s.period > 0.0 && !(s.horizon / s.period <= kMaxHorizonPeriods))
    throw InputError(F(where, "horizon") + ": " + format_number(s.horizon) + " is more than " +
                     format_number(kMaxHorizonPeriods) + " periods of " + format_number(s.period) +
                     " (the documented maximum, verify/invariance_spec.h)");
  s.samples = sample_count(member(j, "samples", where, ""), where, "samples");
  s.beta = parse_beta(j, where);
  const Json& seed = member(j, "seed", where, "");
  if (!seed.is_number_unsigned() && !(seed.is_number_integer() && seed.get<long long>() >= 0))
    throw InputError(F(where, "seed") + ": " + describe(seed) + ", expected an integer >= 0");
  s.seed = seed.get<std::uint64_t>();
  if (j.contains("cover")) s.cover = parse_cover_options(j["cover"], where);
  if (j.contains("delta")) {
    s.delta = finite_number(j["delta"], where, "delta");
    if (!(s.delta > 0.0)) throw InputError(F(where, "delta") + ": must be > 0");
  }
  if (j.contains("boundary_fraction")) {
    s.boundary_fraction = finite_number(j["boundary_fraction"], where, "boundary_fraction");
    if (!(s.boundary_fraction >= 0.0 && s.boundary_fraction <= 1.0))
      throw InputError(F(where, "boundary_fraction") + ": must be in [0, 1]");
  }
  if (j.contains("tolerance")) {
    s.tolerance = finite_number(j["tolerance"], where, "tolerance");
    if (!(s.tolerance >= 0.0)) throw InputError(F(where, "tolerance") + ": must be >= 0");
  }
  if (j.contains("integrator")) {
    const Json& ij = j["integrator"];
    require_object(ij, where, "integrator");
    reject_unknown(ij, {"method", "rtol", "atol", "max_steps"}, where, "integrator");
    if (ij.contains("method")) {
      if (!ij["method"].is_string()) throw InputError(F(where, "integrator.method") + ": expected a string");
      s.integrator.method = integrator_method_from_string(ij["method"].get<std::string>(), F(where, "integrator.method"));
    }
    if (ij.contains("rtol")) s.integrator.rtol = finite_number(ij["rtol"], where, "integrator.rtol");
    if (ij.contains("atol")) s.integrator.atol = finite_number(ij["atol"], where, "integrator.atol");
    if (ij.contains("max_steps")) {
      if (!ij["max_steps"].is_number_integer() || ij["max_steps"].get<long long>() < 1)
        throw InputError(F(where, "integrator.max_steps") + ": expected an integer >= 1");
      s.integrator.max_steps = ij["max_steps"].get<long>();
    }
    if (!(s.integrator.rtol > 0.0) || !(s.integrator.atol > 0.0))
      throw InputError(F(where, "integrator") + ": rtol and atol must be > 0");
  }
  return s;
}

InvarianceSpec load_invariance_spec(const std::string& path) { return parse_invariance_spec(read_json_file(path), path); }

namespace {

// The set a condition's bound is over and, for a claim drawn through a cover, the cover's figures, at the top
// of the condition's JSON (the full records stay in "evidence").
void add_sampling_summary(const Json& evidence, Json* c) {
  if (evidence.contains("sampled_set")) (*c)["sampled_set"] = evidence["sampled_set"];
  if (evidence.contains("cover")) {
    const Json& cover = evidence["cover"];
    (*c)["acceptance_rate"] = cover["acceptance_rate"];
    (*c)["cover_boxes"] = cover["boxes"];
    (*c)["cover_fraction"] = cover["cover_fraction"];
    (*c)["provably_empty"] = cover["provably_empty"];
  }
  if (!evidence.contains("boundary_band")) return;
  const Json& band = evidence["boundary_band"];
  Json summary{{"status", band["status"]}};
  add_sampling_summary(band["evidence"], &summary);
  if (band["evidence"].contains("statistics")) {
    summary["samples"] = band["evidence"]["statistics"]["samples"];
    summary["epsilon"] = band["evidence"]["statistics"]["epsilon"];
  }
  (*c)["boundary_band"] = summary;
}

}  // namespace

Json InvarianceReport::to_json() const {
  Json conds = Json::array();
  Json cond_seconds = Json::object();
  for (const Obligation& o : conditions) {
    Json c = o.to_json();
    c.erase("seconds");
    if (o.evidence.contains("statistics")) {
      const Json& st = o.evidence["statistics"];
      c["samples"] = st["samples"];
      c["epsilon"] = st["epsilon"];
      c["bound"] = st["bound"];
    }
    add_sampling_summary(o.evidence, &c);
    conds.push_back(c);
    cond_seconds[o.name] = o.seconds;
  }
  Json cex = nullptr;
  if (counterexample) {
    cex = counterexample->to_json();
    cex["condition"] = counterexample_condition;
  }
  std::size_t N = 0;
  double beta = 0.0;
  if (!conditions.empty() && conditions.front().settings.contains("samples")) {
    N = conditions.front().settings["samples"].get<std::size_t>();
    beta = conditions.front().settings["beta"].get<double>();
  }
  Json bound{{"samples_per_condition", N}, {"beta", beta}, {"confidence", 1.0 - beta},
             {"epsilon", N > 0 ? Json(sample_bound_epsilon(N, beta)) : Json(nullptr)},
             {"statement", "each certified condition: with confidence 1 - beta, the probability that a fresh sample "
                           "from its sampled_set violates it is below epsilon = ln(1/beta)/N; the invariance "
                           "condition's boundary_band is a separate claim over its own sampled_set, with its own N "
                           "and epsilon"}};
  return Json{{"status", verify::to_string(status)},
              {"counterexample", cex},
              {"conditions", conds},
              {"region", region},
              {"sample_bound", bound},
              {"timings", Json{{"total_seconds", seconds}, {"threads", threads}, {"conditions", cond_seconds}}}};
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// The band claim draws from its own streams: seed mix_seed(seed, kBandSeedIndex).
constexpr std::uint64_t kBandSeedIndex = 0xBA4D;

const char* const kSampledInitial = "i.i.d. uniform on the initial set";
const char* const kSampledUnsafe =
    "i.i.d. from the unsafe set's sampled region (uniform; its near side for a complement or a half-space)";

// check_safety_invariance from i.i.d. uniform states of the cover's set, or the vacuous claim when the cover
// proves the set empty. The evidence gets the cover (with the draws made through it).
Obligation claim_over_cover(const ClosedLoop& loop, const ScalarFunction& phi, const Set& region,
                            InvarianceOptions io, const std::shared_ptr<const LevelSetCover>& cover) {
  Obligation ob;
  if (cover->provably_empty()) {
    ob.status = ObligationStatus::kCertified;
    ob.message = "vacuous: {x in region : " + cover->set_description() +
                 "} is provably empty (interval bounds exclude every box of the region), so no trajectory starts in it";
    ob.evidence["vacuous"] = true;
    ob.settings = io.sampling.to_json();
    ob.settings["horizon"] = io.horizon;
  } else {
    io.sampler.cover = cover;
    ob = check_safety_invariance(loop, phi, region, io);
  }
  ob.evidence["sampled_set"] = "i.i.d. uniform on {x in region : " + cover->set_description() + "}";
  ob.evidence["cover"] = cover->to_json();
  return ob;
}

// The band {-delta <= phi <= 0} ∩ region as its own sampled claim, folded into `ob` (status, counterexample
// when ob has none, message) and recorded whole as ob.evidence["boundary_band"].
void add_band_claim(const InvarianceSpec& spec, const ClosedLoop& loop, const ScalarFunction& phi,
                    InvarianceOptions io, std::size_t samples, Obligation* ob) {
  const auto band = std::make_shared<const LevelSetCover>(phi, *spec.region, -spec.delta, 0.0, spec.cover);
  io.sampling.samples = samples;
  io.sampling.seed = mix_seed(spec.seed, kBandSeedIndex);
  const Obligation b = claim_over_cover(loop, phi, *spec.region, io, band);
  Json j = b.to_json();
  j.erase("name");
  j.erase("seconds");
  j["settings"].erase("boundary_fraction");  // a fraction of the main claim's samples, stated there
  ob->evidence["boundary_band"] = j;
  ob->status = combine(ob->status, b.status);
  if (b.status == ObligationStatus::kRefuted && !ob->counterexample) ob->counterexample = b.counterexample;
  ob->message += "; boundary band: " + b.message;
}

// Condition 3: the uniform claim over {phi <= 0} ∩ region, then the band claim.
Obligation invariance_condition(const InvarianceSpec& spec, const ClosedLoop& loop, const ScalarFunction& phi,
                                const InvarianceOptions& io) {
  Stopwatch clock;
  const auto safe = std::make_shared<const LevelSetCover>(phi, *spec.region, -kInf, 0.0, spec.cover);
  Obligation ob = claim_over_cover(loop, phi, *spec.region, io, safe);
  ob.name = kConditionInvariance;
  ob.settings["delta"] = spec.delta;
  ob.settings["boundary_fraction"] = spec.boundary_fraction;
  const auto band_samples =
      static_cast<std::size_t>(std::ceil(spec.boundary_fraction * static_cast<double>(spec.samples)));
  if (band_samples > 0 && !safe->provably_empty()) add_band_claim(spec, loop, phi, io, band_samples, &ob);
  ob.seconds = clock.seconds();
  return ob;
}

}  // namespace

InvarianceReport run_invariance(const InvarianceSpec& spec, int threads) {
  const auto start = std::chrono::steady_clock::now();
  InvarianceReport rep;
  rep.threads = resolve_threads(threads, spec.samples);
  const std::unique_ptr<ClosedLoop> loop = spec.closed_loop();
  const ScalarFunction phi = spec.phi();
  SamplingSettings sampling;
  sampling.samples = spec.samples;
  sampling.seed = spec.seed;
  sampling.beta = spec.beta;
  sampling.threads = threads;
  InvarianceOptions io;
  io.sampling = sampling;
  io.sampler.delta = spec.delta;       // the evidence's count of boundary samples uses it
  io.sampler.boundary_fraction = 0.0;  // unused: the states come from covers (invariance_condition)
  io.horizon = spec.horizon;
  io.threshold = spec.tolerance;
  io.integrator = spec.integrator;

  rep.conditions.push_back(check_sign_on_set(kConditionInitial, *spec.initial_set, phi, SignCondition::kNonPositive, sampling));
  rep.conditions.back().evidence["sampled_set"] = kSampledInitial;
  rep.conditions.push_back(check_sign_on_set(kConditionUnsafe, *spec.unsafe_set, phi, SignCondition::kPositive, sampling));
  rep.conditions.back().evidence["sampled_set"] = kSampledUnsafe;
  rep.conditions.push_back(invariance_condition(spec, *loop, phi, io));
  rep.conditions.push_back(check_unsafe_avoidance(*loop, *spec.initial_set, *spec.unsafe_set, io));
  rep.conditions.back().name = kConditionReach;
  rep.conditions.back().evidence["sampled_set"] = kSampledInitial;
  rep.region = Json{{"set", spec.region->to_json()}, {"rule", spec.region_rule}};

  rep.status = ObligationStatus::kCertified;
  for (const Obligation& o : rep.conditions) {
    rep.status = combine(rep.status, o.status);
    if (o.status == ObligationStatus::kRefuted && !rep.counterexample && o.counterexample) {
      rep.counterexample = o.counterexample;
      rep.counterexample_condition = o.name;
    }
  }
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return rep;
}

}  // namespace mcv::verify

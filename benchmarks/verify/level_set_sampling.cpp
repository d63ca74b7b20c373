// Sampling a safe set {phi <= 0} that is a tiny part of its region: the interval cover of verify/level_set_cover.h
// (exact uniform i.i.d. states) against plain rejection from the region and the boundary-biased SafeSetSampler
// without a cover (the sampler `mcverify invariance` used before), in the same run.
//
// Cases: the safe set of tasks/examples/small_safe_set_4d.spec.json (a Lyapunov ellipsoid of 1e-6 of its region
// [-10, 10]^4), and the 2-D / 4-D ellipses of tests/verify/level_set_cover_test.cc.
// Usage: bench_level_set_sampling [samples] [plain_draws]   (defaults 10000 and 20000000)

#include <time.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/error.h"
#include "lang/expression.h"
#include "verify/invariance_spec.h"
#include "verify/level_set_cover.h"
#include "verify/sampling.h"

namespace {

using namespace mcv;
using namespace mcv::verify;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::size_t kOldSamplerSamples = 200;  // the old sampler gives up after 10000 draws each: keep it short

double cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

struct Clock {
  double cpu0 = cpu_seconds();
  std::chrono::steady_clock::time_point wall0 = std::chrono::steady_clock::now();
  double cpu() const { return cpu_seconds() - cpu0; }
  double wall() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count(); }
};

struct Case {
  std::string name;
  ScalarFunction phi;
  std::unique_ptr<Set> region;
};

Case from_spec(const std::string& path) {
  const InvarianceSpec s = load_invariance_spec(path);
  return Case{path, s.phi(), s.region->clone()};
}

Case ellipse(const std::string& name, const std::string& text, int n, double half_width) {
  std::vector<std::string> vars;
  for (int i = 0; i < n; ++i) vars.push_back("x" + std::to_string(i));
  return Case{name, scalar_function(lang::Expression::parse(text, vars, name)),
              make_box(Eigen::VectorXd::Constant(n, -half_width), Eigen::VectorXd::Constant(n, half_width))};
}

void cover_sampling(const Case& c, std::size_t samples) {
  Clock build;
  const LevelSetCover cover(c.phi, *c.region, -kInf, 0.0);
  const double build_cpu = build.cpu(), build_wall = build.wall();
  std::vector<double> x(static_cast<std::size_t>(cover.dimension()));
  Clock draw;
  for (std::size_t i = 0; i < samples; ++i) {
    Rng rng = sample_stream(1, i);
    cover.sample(rng, x.data());
  }
  std::printf("  cover:  %zu boxes (%zu inside), %.3g of the region; build %.3f s CPU (%.3f wall); "
              "%zu samples in %.3f s CPU (%.3f wall), acceptance %.4f, %.2f us per sample\n",
              cover.boxes(), cover.inside_boxes(), cover.cover_volume() / cover.region_box_volume(), build_cpu,
              build_wall, samples, draw.cpu(), draw.wall(), cover.acceptance_rate(), 1e6 * draw.cpu() / samples);
}

void plain_rejection(const Case& c, std::size_t draws) {
  std::vector<double> x(static_cast<std::size_t>(c.region->dimension()));
  Rng rng(7);
  std::size_t accepted = 0;
  Clock clock;
  for (std::size_t k = 0; k < draws; ++k) {
    c.region->sample(rng, x.data());
    accepted += c.phi.value(x.data()) <= 0.0 ? 1 : 0;
  }
  const double cpu = clock.cpu();
  std::printf("  plain:  %zu draws in %.3f s CPU (%.3f wall), %zu accepted: acceptance %.3g, ", draws, cpu,
              clock.wall(), accepted, static_cast<double>(accepted) / draws);
  if (accepted > 0) std::printf("%.0f us per sample\n", 1e6 * cpu / accepted);
  else std::printf("no sample\n");
}

void old_sampler(const Case& c) {
  SafeSetSampler s;  // no cover: the boundary-biased draws, 10000 attempts each
  std::vector<double> x(static_cast<std::size_t>(c.region->dimension()));
  std::size_t failed = 0;
  Clock clock;
  for (std::size_t i = 0; i < kOldSamplerSamples; ++i) {
    Rng rng = sample_stream(1, i);
    try {
      s.sample(c.phi, *c.region, rng, x.data());
    } catch (const NumericalError&) {
      ++failed;
    }
  }
  std::printf("  old SafeSetSampler (boundary_fraction 0.5): %zu of %zu samples gave up after %d attempts "
              "(%.3f s CPU)\n", failed, kOldSamplerSamples, s.max_attempts, clock.cpu());
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t samples = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 10000;
  const std::size_t draws = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 20000000;
  std::vector<Case> cases;
  cases.push_back(from_spec("tasks/examples/small_safe_set_4d.spec.json"));
  cases.push_back(ellipse("2-D ellipse in [-10, 10]^2 (3.8e-4 of it)",
                          "2*(x0 - 1.5)**2 + 1.2*(x0 - 1.5)*(x1 + 2) + (x1 + 2)**2 - 0.0625", 2, 10.0));
  cases.push_back(ellipse("4-D ellipsoid in [-5, 5]^4 (4.4e-6 of it)",
                          "3*(x0-0.5)**2 + (x0-0.5)*(x1+1) + 0.4*(x0-0.5)*(x3-2) + 2*(x1+1)**2 + "
                          "0.6*(x1+1)*(x2-0.25) + 1.5*(x2-0.25)**2 + 0.2*(x2-0.25)*(x3-2) + (x3-2)**2 - 0.16",
                          4, 5.0));
  for (const Case& c : cases) {
    std::printf("%s\n", c.name.c_str());
    cover_sampling(c, samples);
    plain_rejection(c, draws);
    old_sampler(c);
  }
  return 0;
}

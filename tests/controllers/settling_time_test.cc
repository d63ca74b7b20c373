// The settling time of a controller's model-exact error dynamics (Controller::error_settling_time), checked
// against the closed-form free response of e'' + kd e' + kp e = 0 from initial conditions around the unit circle
// of [e, e' / sqrt(kp)], and the PoseForceController's slowest pose axis.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "controllers/arm_controllers.h"

namespace mcv::controllers {
namespace {

// Largest |[e, e'/w](t)| over initial conditions on the unit circle (closed form through the roots).
double worst_response(double kp, double kd, double t) {
  using C = std::complex<double>;
  const double w = std::sqrt(kp);
  const C disc = std::sqrt(C(kd * kd - 4.0 * kp));
  const C s1 = 0.5 * (-kd + disc), s2 = 0.5 * (-kd - disc);
  double worst = 0.0;
  for (int k = 0; k < 720; ++k) {
    const double a = 2.0 * M_PI * k / 720.0;
    const double e0 = std::cos(a), v0 = w * std::sin(a);
    C e, v;
    if (std::abs(s1 - s2) < 1e-9 * std::abs(s1)) {  // double root: (e0 + (v0 - s e0) t) e^{st}
      const C s = s1, c = v0 - s * e0;
      e = (e0 + c * t) * std::exp(s * t);
      v = (c + s * (e0 + c * t)) * std::exp(s * t);
    } else {  // e = c1 e^{s1 t} + c2 e^{s2 t}
      const C c1 = (v0 - s2 * e0) / (s1 - s2), c2 = e0 - c1;
      e = c1 * std::exp(s1 * t) + c2 * std::exp(s2 * t);
      v = c1 * s1 * std::exp(s1 * t) + c2 * s2 * std::exp(s2 * t);
    }
    worst = std::max(worst, std::hypot(e.real(), v.real() / w));
  }
  return worst;
}

// The 720 directions resolve the worst case to cos(pi/720) ~ 1 - 1e-5 of it; the grid of the settling time is
// t_end / 2e5, so just before t_s the response is still outside the band by more than the directions' error.
constexpr double kDirectionsTol = 1e-4;

class SettlingTime : public ::testing::TestWithParam<std::pair<double, double>> {};

TEST_P(SettlingTime, IsTheLastTimeTheFreeResponseLeavesTheBand) {
  const auto [kp, kd] = GetParam();
  const std::optional<double> ts = second_order_settling_time(kp, kd);
  ASSERT_TRUE(ts.has_value());
  for (double f : {1.0, 1.01, 1.1, 1.5, 2.0, 4.0, 10.0})
    EXPECT_LE(worst_response(kp, kd, *ts * f), kSettlingFraction * (1.0 + kDirectionsTol)) << "t = " << *ts * f;
  // Some time shortly before t_s is outside the band (the answer is not an over-estimate by more than 2 %).
  double outside = 0.0;
  for (double f = 0.98; f < 1.0; f += 0.001) outside = std::max(outside, worst_response(kp, kd, *ts * f));
  EXPECT_GT(outside, kSettlingFraction * (1.0 - kDirectionsTol));
}

INSTANTIATE_TEST_SUITE_P(Gains, SettlingTime,
                         ::testing::Values(std::make_pair(400.0, 40.0),     // critical, the pose-axis default
                                           std::make_pair(1600.0, 80.0),    // critical
                                           std::make_pair(100.0, 4.0),      // underdamped (zeta 0.2)
                                           std::make_pair(25.0, 100.0)));   // overdamped (zeta 10)

TEST(SettlingTime, LoopsThatNeverSettleHaveNone) {
  EXPECT_FALSE(second_order_settling_time(400.0, 0.0));   // undamped oscillator
  EXPECT_FALSE(second_order_settling_time(0.0, 40.0));    // a damper: the position error stays
  EXPECT_FALSE(second_order_settling_time(-1.0, 40.0));
  EXPECT_FALSE(second_order_settling_time(NAN, 40.0));
}

TEST(SettlingTime, PoseForceControllerReportsItsSlowestPoseAxis) {
  const ArmModel arm = setup_arm_model("kinova_gen3");
  PoseForceGains g;
  g.pose_stiffness << 1600, 1600, 1600, 100, 1600, 400;
  g.pose_damping << 80, 80, 80, 20, 80, 40;
  Vector6d mask = Vector6d::Zero();
  // Axis 3 (x, the slowest) is a pose axis: it sets the time.
  const PoseForceController pose(arm, mask, g);
  EXPECT_DOUBLE_EQ(*pose.error_settling_time(), *second_order_settling_time(100.0, 20.0));
  // Force-controlled, it no longer counts: the next slowest pose axis (z) does.
  mask(3) = 1.0;
  const PoseForceController hybrid(arm, mask, g);
  EXPECT_DOUBLE_EQ(*hybrid.error_settling_time(), *second_order_settling_time(400.0, 40.0));
  // Only force axes: the commanded wrench acts at once.
  const PoseForceController force(arm, Vector6d::Ones(), g);
  EXPECT_EQ(*force.error_settling_time(), 0.0);
  // Stiffness-only controllers are not model-exact: no settling time is claimed.
  EXPECT_FALSE(CartesianStiffnessController(arm).error_settling_time());
  EXPECT_FALSE(JointStiffnessController(arm).error_settling_time());
}

}  // namespace
}  // namespace mcv::controllers

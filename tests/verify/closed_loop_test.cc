#include "verify/closed_loop.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace mcv::verify {
namespace {

TEST(ClosedLoop, LinearContinuousEvaluatesAxAndJacobian) {
  Eigen::MatrixXd A(2, 2);
  A << 0, 1, -2, -3;
  auto loop = make_linear_continuous_loop(A);
  EXPECT_EQ(loop->time_model(), TimeModel::kContinuous);
  EXPECT_EQ(loop->state_dimension(), 2);
  const double x[2] = {1.5, -0.5};
  double xd[2];
  loop->rhs(0.0, x, nullptr, xd);
  EXPECT_DOUBLE_EQ(xd[0], -0.5);
  EXPECT_DOUBLE_EQ(xd[1], -3.0 + 1.5);
  ASSERT_TRUE(loop->has_jacobian());
  Eigen::MatrixXd J(2, 2);
  loop->jacobian(0.0, x, nullptr, J.data());
  EXPECT_EQ(J, A);
}

TEST(ClosedLoop, SampledDataLoopHoldsInputAndClonesIndependently) {
  Eigen::MatrixXd A(1, 1), B(1, 1), K(1, 1);
  A << 0;
  B << 1;
  K << 2;
  auto loop = make_linear_sampled_data_loop(A, B, K, 0.1);
  EXPECT_EQ(loop->time_model(), TimeModel::kSampledData);
  EXPECT_EQ(loop->input_dimension(), 1);
  EXPECT_DOUBLE_EQ(loop->period(), 0.1);
  auto copy = loop->clone();
  const double x = 3.0;
  double u = 0.0, xd = 0.0;
  copy->control(0.0, &x, &u);
  EXPECT_DOUBLE_EQ(u, -6.0);
  copy->rhs(0.0, &x, &u, &xd);
  EXPECT_DOUBLE_EQ(xd, -6.0);
  EXPECT_THROW(copy->step(0.0, &x, &xd), std::logic_error);
}

TEST(ClosedLoop, DiscreteLoopSteps) {
  Eigen::MatrixXd A(1, 1);
  A << 0.5;
  auto loop = make_linear_discrete_loop(A, 0.2);
  const double x = 4.0;
  double y = 0.0;
  loop->step(0.0, &x, &y);
  EXPECT_DOUBLE_EQ(y, 2.0);
  EXPECT_THROW(loop->control(0.0, &x, &y), std::logic_error);
}

TEST(ClosedLoop, RejectsBadArguments) {
  EXPECT_THROW(make_continuous_loop(0, [](double, const double*, double*) {}), InputError);
  EXPECT_THROW(make_continuous_loop(2, VectorField{}), InputError);
  EXPECT_THROW(make_sampled_data_loop(
                   1, 1, 0.0, [](double, const double*, const double*, double*) {}, [](double, const double*, double*) {}),
               InputError);
  EXPECT_THROW(make_linear_continuous_loop(Eigen::MatrixXd(2, 3)), InputError);
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(2, 2);
  A(0, 1) = std::nan("");
  EXPECT_THROW(make_linear_continuous_loop(A), InputError);
  EXPECT_THROW(make_linear_sampled_data_loop(Eigen::MatrixXd::Zero(2, 2), Eigen::MatrixXd::Zero(2, 1),
                                             Eigen::MatrixXd::Zero(2, 2), 0.1),
               InputError);
}

}  // namespace
}  // namespace mcv::verify

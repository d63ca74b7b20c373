#include "reports/svg_plot.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"

namespace mcv::reports {
namespace {

int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

TEST(NiceTicks, CoverTheRangeWithRoundSteps) {
  const auto t = nice_ticks(0.03, 9.7);
  ASSERT_GE(t.size(), 3u);
  EXPECT_LE(t.front(), 0.03);
  EXPECT_GE(t.back(), 9.7);
  const double step = t[1] - t[0];
  const double mant = step / std::pow(10.0, std::floor(std::log10(step)));
  EXPECT_TRUE(std::abs(mant - 1) < 1e-9 || std::abs(mant - 2) < 1e-9 || std::abs(mant - 5) < 1e-9) << step;
}

TEST(LinePlot, DrawsOnePathPerSeriesAndEscapesText) {
  Series a{"angle <rad>", {0, 1, 2}, {0.1, 0.05, 0.0}};
  Series b{"y", {0, 1, 2}, {0, NAN, 0.02}};
  PlotOptions opt;
  opt.title = "pole & cart";
  opt.x_label = "t (s)";
  opt.reference_lines = {0.02};
  const std::string svg = line_plot({a, b}, opt);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_EQ(count(svg, "<path"), 2);
  EXPECT_NE(svg.find("pole &amp; cart"), std::string::npos);
  EXPECT_NE(svg.find("angle &lt;rad&gt;"), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);  // the NaN point breaks the line instead of being printed
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);  // reference line
}

TEST(LinePlot, RejectsMismatchedSeries) {
  EXPECT_THROW(line_plot({Series{"s", {0, 1}, {0}}}, {}), InputError);
}

TEST(EigenvaluePlot, MarksUnstableEigenvaluesRed) {
  Eigen::VectorXcd ev(3);
  ev << std::complex<double>(-1, 2), std::complex<double>(-1, -2), std::complex<double>(0.5, 0);
  PlotOptions opt;
  opt.title = "eig";
  const std::string c = eigenvalue_plot({{"A - BK", ev}}, false, opt);
  EXPECT_EQ(count(c, "<circle"), 3);
  EXPECT_EQ(count(c, "#FF0000"), 1);
  const std::string d = eigenvalue_plot({{"Phi", ev}}, true, opt);
  EXPECT_EQ(count(d, "#FF0000"), 2);  // |-1 +- 2i| > 1 is unstable in discrete time; 0.5 is stable
}

}  // namespace
}  // namespace mcv::reports

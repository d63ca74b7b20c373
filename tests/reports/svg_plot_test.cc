#include "reports/svg_plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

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
  opt.reference_lines = {{0.02, "threshold 0.02"}};
  const std::string svg = line_plot({a, b}, opt);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_EQ(count(svg, "<path"), 2);
  EXPECT_NE(svg.find("pole &amp; cart"), std::string::npos);
  EXPECT_NE(svg.find("angle &lt;rad&gt;"), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);  // the NaN point breaks the line instead of being printed
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);  // reference line
  EXPECT_NE(svg.find(">threshold 0.02</text>"), std::string::npos);  // named in the legend
}

// The x coordinates of every <text ...> element whose content is `label`.
std::vector<double> text_x(const std::string& svg, const std::string& label) {
  std::vector<double> xs;
  const std::string tail = ">" + label + "</text>";
  for (auto p = svg.find(tail); p != std::string::npos; p = svg.find(tail, p + 1)) {
    const auto open = svg.rfind("<text", p);
    const auto x = svg.find("x=\"", open);
    xs.push_back(std::stod(svg.substr(x + 3)));
  }
  return xs;
}

TEST(LinePlot, TheLegendSitsRightOfThePlotFrame) {
  PlotOptions opt;
  opt.width = 400;
  opt.vertical_lines = {{1.5, "settle time"}};
  const std::string svg = line_plot({Series{"a long series label (rad)", {0, 1, 2}, {0, 1, 2}}}, opt);
  for (const char* label : {"a long series label (rad)", "settle time"}) {
    const auto xs = text_x(svg, label);
    ASSERT_EQ(xs.size(), 1u) << label;
    EXPECT_GE(xs[0], opt.width) << label;  // right of the frame, which ends at opt.width
  }
  EXPECT_EQ(svg.find("width=\"400\""), std::string::npos);  // the picture grew by the legend's width
}

TEST(LinePlot, ManySeriesShareOneLegendLine) {
  std::vector<Series> many;
  for (int i = 0; i < 30; ++i) many.push_back(Series{"sample " + std::to_string(i), {0, 1}, {0, double(i)}});
  PlotOptions opt;
  opt.max_legend_entries = 5;
  opt.legend_note = "all 30 of 30 samples drawn";
  const std::string svg = line_plot(many, opt);
  EXPECT_EQ(count(svg, "<path"), 30);
  EXPECT_TRUE(text_x(svg, "sample 5").empty());
  EXPECT_EQ(text_x(svg, "... and 26 more series").size(), 1u);
  EXPECT_EQ(text_x(svg, "all 30 of 30 samples drawn").size(), 1u);
}

TEST(LinePlot, LogAxisDropsNonPositivePointsAndTicksPowersOfTen) {
  PlotOptions opt;
  opt.log_y = true;
  const std::string svg = line_plot({Series{"V ratio", {0, 1, 2, 3}, {1, 1e-2, 0.0, 1e-4}}}, opt);
  const auto p = svg.find("<path d=\"");
  const std::string d = svg.substr(p, svg.find('"', p + 9) - p);
  EXPECT_EQ(count(d, "M"), 2);  // the zero breaks the line into two pieces
  EXPECT_EQ(count(d, "L"), 1);
  for (const char* tick : {">1</text>", ">0.01</text>", ">1.0e-04</text>"}) EXPECT_NE(svg.find(tick), std::string::npos) << tick;
}

TEST(UnitCircleMarginPlot, SeparatesEigenvaluesCloseToOneAndMarksNeutralModes) {
  Eigen::VectorXcd z(4);
  z << std::complex<double>(1.0, 0.0), std::complex<double>(0.9999, 0.0), std::complex<double>(0.9995, 0.0),
      std::complex<double>(1.002, 0.0);
  PlotOptions opt;
  const std::string svg = unit_circle_margin_plot(z, {std::complex<double>(1.0, 0.0)}, opt);
  std::vector<double> cy;
  for (auto p = svg.find("<circle"); p != std::string::npos; p = svg.find("<circle", p + 1))
    if (svg.find("cy=\"", p) < svg.find("/>", p)) cy.push_back(std::stod(svg.substr(svg.find("cy=\"", p) + 4)));
  ASSERT_GE(cy.size(), 4u);
  // Sorted by |z|: 1.002 (unstable), 1.0 (neutral), 0.9999, 0.9995; the two stable ones are a decade apart in
  // 1 - |z| (1e-4 and 5e-4): well apart on the log axis, where on the unit-circle plot they would overlap.
  EXPECT_GT(std::abs(cy[2] - cy[3]), 20.0);
  EXPECT_NE(svg.find("neutral mode"), std::string::npos);
  EXPECT_NE(svg.find("#FF0000"), std::string::npos);  // 1.002 is not neutral: unstable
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
  // Three eigenvalues, plus the legend's markers: one for the set and one for "Re >= 0" (red).
  EXPECT_EQ(count(c, "<circle"), 5);
  EXPECT_EQ(count(c, "#FF0000"), 2);
  const std::string d = eigenvalue_plot({{"Phi", ev}}, true, opt);
  EXPECT_EQ(count(d, "#FF0000"), 3);  // |-1 +- 2i| > 1 is unstable in discrete time (0.5 is stable), and the legend
}

}  // namespace
}  // namespace mcv::reports

namespace mcv::reports {
namespace {

// The reference line is drawn where its value lies on the final (tick-extended) axis: halfway between the
// y ticks 0 and 1 for the value 0.5. (It was once drawn on the range before the axis was extended to its ticks.)
TEST(LinePlot, ReferenceLinesSitAtTheirValueOnTheFinalAxis) {
  PlotOptions opt;
  opt.reference_lines = {{0.5, "half"}};
  const std::string svg = line_plot({Series{"s", {0, 1}, {0.03, 0.97}}}, opt);
  const auto tick_y = [&](const std::string& label) {
    const auto p = svg.find("text-anchor=\"end\">" + label + "</text>");
    const auto y = svg.rfind("y=\"", p);
    return std::stod(svg.substr(y + 3)) - 4.0;  // labels sit 4 px below their tick
  };
  const auto dash = svg.find("stroke-dasharray");
  const auto y1 = svg.rfind("y1=\"", dash);
  const double line_y = std::stod(svg.substr(y1 + 4));
  EXPECT_NEAR(line_y, 0.5 * (tick_y("0") + tick_y("1")), 0.11);  // pixel coordinates are printed to 0.1 px
}

}  // namespace
}  // namespace mcv::reports

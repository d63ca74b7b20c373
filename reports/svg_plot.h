#pragma once
// Self-contained SVG plots for reports: time series (line plots) and eigenvalues in the complex plane.
// Output is a standalone <svg> element (no scripts, no external resources) that HTML reports inline.

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace mcv::reports {

struct Series {
  std::string label;
  std::vector<double> x, y;  // same length; non-finite points break the line
};

struct PlotOptions {
  std::string title;
  std::string x_label;
  std::string y_label;
  int width = 640;   // px
  int height = 320;  // px
  // Horizontal reference lines (e.g. success thresholds), drawn dashed.
  std::vector<double> reference_lines;
};

// A line plot of the series. Axis ranges cover all finite points with "nice" ticks (1, 2, 5 x 10^k).
// Throws mcv::InputError when a series' x and y differ in length.
std::string line_plot(const std::vector<Series>& series, const PlotOptions& options);

// Eigenvalues as points in the complex plane, with the imaginary axis (continuous: stable is Re < 0) or the unit
// circle (discrete: stable is |z| < 1) drawn for reference. Points outside the stable region are drawn in red.
std::string eigenvalue_plot(const std::vector<std::pair<std::string, Eigen::VectorXcd>>& sets, bool discrete,
                            const PlotOptions& options);

// "Nice" tick positions covering [lo, hi] with about `target` ticks (Heckbert's labelling).
std::vector<double> nice_ticks(double lo, double hi, int target = 5);

// Escapes &, <, >, " for SVG/HTML text.
std::string xml_escape(const std::string& s);

}  // namespace mcv::reports

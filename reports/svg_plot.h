#pragma once
// Self-contained SVG plots for reports: time series (line plots) and eigenvalues in the complex plane.
// Output is a standalone <svg> element (no scripts, no external resources) that HTML reports inline.

#include <Eigen/Dense>
#include <complex>
#include <string>
#include <vector>

namespace mcv::reports {

struct Series {
  std::string label;
  std::vector<double> x, y;  // same length; non-finite points break the line
};

// A dashed reference line at `value`, named in the legend by `label` (e.g. "success band +-0.2 rad").
struct ReferenceLine {
  double value = 0.0;
  std::string label;
};

struct PlotOptions {
  std::string title;
  std::string x_label;
  std::string y_label;
  int width = 640;   // px, of the plot area with its axes; the legend is added to the right of it
  int height = 320;  // px
  std::vector<ReferenceLine> reference_lines;  // horizontal (thresholds, bands)
  std::vector<ReferenceLine> vertical_lines;   // vertical (e.g. the settle time)
  bool log_y = false;                          // log10 y axis; points with y <= 0 are not drawn
  std::size_t max_legend_entries = 12;         // series beyond it share one "... and K more" entry
  std::string legend_note;                     // a last legend line, e.g. "20 of 30 samples drawn"
};

// A line plot of the series. Axis ranges cover all finite points with "nice" ticks (1, 2, 5 x 10^k; powers of ten
// on a log axis). The legend sits to the right of the plot frame, never over the curves; reference lines are
// labelled there. Throws mcv::InputError when a series' x and y differ in length.
std::string line_plot(const std::vector<Series>& series, const PlotOptions& options);

// Eigenvalues as points in the complex plane, with the imaginary axis (continuous: stable is Re < 0) or the unit
// circle (discrete: stable is |z| < 1) drawn for reference. Points outside the stable region are drawn in red.
std::string eigenvalue_plot(const std::vector<std::pair<std::string, Eigen::VectorXcd>>& sets, bool discrete,
                            const PlotOptions& options);

// The zoom near z = 1 of a discrete spectrum: one point per eigenvalue, sorted by modulus, at its distance to the
// unit circle 1 - |z| on a log axis, so that eigenvalues that all lie within 1e-3 of z = 1 (a 1 kHz sampled
// system) stay distinguishable. Eigenvalues in `neutral` (those semistability allows on the unit circle; matched
// within 1e-9) are drawn as rings at the axis floor and named in the legend; other eigenvalues with |z| >= 1 are
// red at the floor.
std::string unit_circle_margin_plot(const Eigen::VectorXcd& eigenvalues,
                                    const std::vector<std::complex<double>>& neutral, const PlotOptions& options);

// "Nice" tick positions covering [lo, hi] with about `target` ticks (Heckbert's labelling).
std::vector<double> nice_ticks(double lo, double hi, int target = 5);

// Escapes &, <, >, " for SVG/HTML text.
std::string xml_escape(const std::string& s);

}  // namespace mcv::reports

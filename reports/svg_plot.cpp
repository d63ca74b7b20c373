#include "reports/svg_plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace mcv::reports {

namespace {

// Colour-blind-safe palette (Okabe-Ito).
const char* const kPalette[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442",
                                "#000000"};
constexpr int kMarginLeft = 64, kMarginRight = 16, kMarginTop = 28, kMarginBottom = 44;

double nice_number(double x, bool round) {
  const double e = std::floor(std::log10(x));
  const double f = x / std::pow(10.0, e);
  double nf;
  if (round)
    nf = f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10;
  else
    nf = f <= 1 ? 1 : f <= 2 ? 2 : f <= 5 ? 5 : 10;
  return nf * std::pow(10.0, e);
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  // Empty or degenerate ranges get a unit width around their value so the plot stays drawable.
  void finish() {
    if (!(lo <= hi)) {
      lo = -1;
      hi = 1;
    } else if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) {
      const double pad = std::max(1e-3, 0.1 * std::abs(hi));
      lo -= pad;
      hi += pad;
    }
  }
};

// Maps data coordinates to pixels inside the plot frame.
struct Frame {
  PlotOptions opt;
  Range xr, yr;
  double px(double x) const {
    return kMarginLeft + (x - xr.lo) / (xr.hi - xr.lo) * (opt.width - kMarginLeft - kMarginRight);
  }
  double py(double y) const {
    return opt.height - kMarginBottom - (y - yr.lo) / (yr.hi - yr.lo) * (opt.height - kMarginTop - kMarginBottom);
  }
};

std::string tick_label(double v) {
  if (v == 0) return "0";
  const double a = std::abs(v);
  if (a >= 1e4 || a < 1e-3) return fmt::format("{:.1e}", v);
  return fmt::format("{:g}", v);
}

// Frame, ticks, grid, labels and title; extends the ranges to the outermost ticks.
std::string axes(Frame* f) {
  const auto xt = nice_ticks(f->xr.lo, f->xr.hi);
  const auto yt = nice_ticks(f->yr.lo, f->yr.hi);
  f->xr.lo = std::min(f->xr.lo, xt.front());
  f->xr.hi = std::max(f->xr.hi, xt.back());
  f->yr.lo = std::min(f->yr.lo, yt.front());
  f->yr.hi = std::max(f->yr.hi, yt.back());
  const PlotOptions& o = f->opt;
  std::string s = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" "
      "font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"{0}\" height=\"{1}\" fill=\"white\"/>\n",
      o.width, o.height);
  for (double t : xt) {
    s += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2}\" stroke=\"#e5e5e5\"/>\n", f->px(t),
                     kMarginTop, o.height - kMarginBottom);
    s += fmt::format("<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", f->px(t),
                     o.height - kMarginBottom + 14, tick_label(t));
  }
  for (double t : yt) {
    s += fmt::format("<line x1=\"{1}\" y1=\"{0:.1f}\" x2=\"{2}\" y2=\"{0:.1f}\" stroke=\"#e5e5e5\"/>\n", f->py(t),
                     kMarginLeft, o.width - kMarginRight);
    s += fmt::format("<text x=\"{}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>\n", kMarginLeft - 4,
                     f->py(t) + 4, tick_label(t));
  }
  s += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#333\"/>\n",
                   kMarginLeft, kMarginTop, o.width - kMarginLeft - kMarginRight,
                   o.height - kMarginTop - kMarginBottom);
  s += fmt::format("<text x=\"{}\" y=\"16\" text-anchor=\"middle\" font-size=\"13\">{}</text>\n", o.width / 2,
                   xml_escape(o.title));
  s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n",
                   (kMarginLeft + o.width - kMarginRight) / 2, o.height - 8, xml_escape(o.x_label));
  s += fmt::format("<text transform=\"translate(14,{}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
                   (kMarginTop + o.height - kMarginBottom) / 2, xml_escape(o.y_label));
  return s;
}

std::string legend(const std::vector<std::string>& labels, const PlotOptions& o) {
  std::string s;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const double y = kMarginTop + 12 + 14.0 * i;
    const double x = o.width - kMarginRight - 150;
    s += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"{}\" stroke-width=\"2\"/>",
                     x, y - 4, x + 18, y - 4, kPalette[i % 8]);
    s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\">{}</text>\n", x + 22, y, xml_escape(labels[i]));
  }
  return s;
}

}  // namespace

std::string xml_escape(const std::string& in) {
  std::string out;
  out.reserve(in.size());
  for (char c : in) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!(hi > lo)) return {lo};
  const double range = nice_number(hi - lo, false);
  const double step = nice_number(range / std::max(1, target - 1), true);
  std::vector<double> ticks;
  for (double t = std::floor(lo / step) * step; t <= std::ceil(hi / step) * step + 0.5 * step; t += step)
    ticks.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
  return ticks;
}

std::string line_plot(const std::vector<Series>& series, const PlotOptions& options) {
  Frame f{options, {}, {}};
  for (const auto& s : series) {
    if (s.x.size() != s.y.size())
      throw InputError("plot \"" + options.title + "\": series \"" + s.label + "\" has " +
                       std::to_string(s.x.size()) + " x values and " + std::to_string(s.y.size()) + " y values");
    for (double v : s.x) f.xr.add(v);
    for (double v : s.y) f.yr.add(v);
  }
  for (double r : options.reference_lines) f.yr.add(r);
  f.xr.finish();
  f.yr.finish();
  std::string svg = axes(&f);
  for (double r : options.reference_lines)
    svg += fmt::format("<line x1=\"{}\" y1=\"{:.1f}\" x2=\"{}\" y2=\"{:.1f}\" stroke=\"#999\" stroke-dasharray=\"4 3\"/>\n",
                       kMarginLeft, f.py(r), options.width - kMarginRight, f.py(r));
  std::vector<std::string> labels;
  for (std::size_t k = 0; k < series.size(); ++k) {
    const Series& s = series[k];
    labels.push_back(s.label);
    // Thin long series to at most ~2 points per pixel column: the picture is the same, the file much smaller.
    const std::size_t stride = std::max<std::size_t>(1, s.x.size() / (2 * static_cast<std::size_t>(options.width)));
    std::string path;
    bool pen_down = false;
    for (std::size_t i = 0; i < s.x.size(); i += stride) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        pen_down = false;
        continue;
      }
      path += fmt::format("{}{:.1f},{:.1f} ", pen_down ? "L" : "M", f.px(s.x[i]), f.py(s.y[i]));
      pen_down = true;
    }
    svg += fmt::format("<path d=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\"/>\n", path, kPalette[k % 8]);
  }
  svg += legend(labels, options);
  svg += "</svg>\n";
  return svg;
}

std::string eigenvalue_plot(const std::vector<std::pair<std::string, Eigen::VectorXcd>>& sets, bool discrete,
                            const PlotOptions& options) {
  Frame f{options, {}, {}};
  for (const auto& [label, ev] : sets)
    for (Eigen::Index i = 0; i < ev.size(); ++i) {
      f.xr.add(ev(i).real());
      f.yr.add(ev(i).imag());
    }
  if (discrete) {
    f.xr.add(-1.05);
    f.xr.add(1.05);
    f.yr.add(-1.05);
    f.yr.add(1.05);
  } else {
    f.xr.add(0.0);
  }
  f.xr.finish();
  f.yr.finish();
  std::string svg = axes(&f);
  if (discrete) {
    std::string path;
    for (int k = 0; k <= 128; ++k) {
      const double a = 2 * M_PI * k / 128;
      path += fmt::format("{}{:.1f},{:.1f} ", k ? "L" : "M", f.px(std::cos(a)), f.py(std::sin(a)));
    }
    svg += fmt::format("<path d=\"{}\" fill=\"none\" stroke=\"#666\" stroke-dasharray=\"4 3\"/>\n", path);
  } else {
    svg += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2}\" stroke=\"#666\" stroke-dasharray=\"4 3\"/>\n",
                       f.px(0.0), kMarginTop, options.height - kMarginBottom);
  }
  std::vector<std::string> labels;
  for (std::size_t k = 0; k < sets.size(); ++k) {
    labels.push_back(sets[k].first);
    const Eigen::VectorXcd& ev = sets[k].second;
    for (Eigen::Index i = 0; i < ev.size(); ++i) {
      const bool stable = discrete ? std::abs(ev(i)) < 1.0 : ev(i).real() < 0.0;
      svg += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3.5\" fill=\"{}\" stroke=\"{}\"/>\n",
                         f.px(ev(i).real()), f.py(ev(i).imag()), stable ? kPalette[k % 8] : "#FF0000",
                         stable ? "none" : "#000");
    }
  }
  svg += legend(labels, options);
  svg += "</svg>\n";
  return svg;
}

}  // namespace mcv::reports

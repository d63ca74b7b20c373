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

// One legend line: a solid line (series), a dashed line (reference) or a marker (eigenvalues), or only text.
struct LegendEntry {
  enum class Kind { kLine, kDashed, kMarker, kRing, kText } kind = Kind::kLine;
  std::string colour, label;
};

constexpr double kLegendCharWidth = 6.2;  // px per character at font-size 11 (sans-serif, average)
constexpr int kLegendMaxWidth = 260;

int legend_width(const std::vector<LegendEntry>& entries) {
  if (entries.empty()) return 0;
  std::size_t longest = 0;
  for (const LegendEntry& e : entries) longest = std::max(longest, e.label.size());
  return std::min(kLegendMaxWidth, 36 + static_cast<int>(kLegendCharWidth * static_cast<double>(longest)));
}

// Maps data coordinates to pixels inside the plot frame; the legend lives right of the frame.
struct Frame {
  PlotOptions opt;
  Range xr, yr;  // on a log axis, yr holds log10 of the data
  int legend_w = 0;
  int total_width() const { return opt.width + legend_w; }
  double px(double x) const {
    return kMarginLeft + (x - xr.lo) / (xr.hi - xr.lo) * (opt.width - kMarginLeft - kMarginRight);
  }
  // y in data units (log10 is applied here on a log axis); non-finite for y <= 0 there.
  double py(double y) const {
    const double v = opt.log_y ? (y > 0 ? std::log10(y) : NAN) : y;
    return opt.height - kMarginBottom - (v - yr.lo) / (yr.hi - yr.lo) * (opt.height - kMarginTop - kMarginBottom);
  }
  double y_floor_px() const { return opt.height - kMarginBottom; }
  void add_y(double y) { yr.add(opt.log_y ? (y > 0 ? std::log10(y) : NAN) : y); }
};

std::string tick_label(double v) {
  if (v == 0) return "0";
  const double a = std::abs(v);
  if (a >= 1e4 || a < 1e-3) return fmt::format("{:.1e}", v);
  return fmt::format("{:g}", v);
}

// Ticks of the y axis in data units (powers of ten on a log axis); extends yr to the outer ones.
std::vector<double> y_ticks(Frame* f) {
  if (!f->opt.log_y) {
    const auto t = nice_ticks(f->yr.lo, f->yr.hi);
    f->yr.lo = std::min(f->yr.lo, t.front());
    f->yr.hi = std::max(f->yr.hi, t.back());
    return t;
  }
  f->yr.lo = std::floor(f->yr.lo);
  f->yr.hi = std::max(std::ceil(f->yr.hi), f->yr.lo + 1);
  const int decades = static_cast<int>(f->yr.hi - f->yr.lo);
  const int step = std::max(1, (decades + 5) / 6);
  std::vector<double> t;
  for (int e = static_cast<int>(f->yr.lo); e <= static_cast<int>(f->yr.hi); e += step) t.push_back(std::pow(10.0, e));
  return t;
}

// Frame, ticks, grid, labels and title; extends the ranges to the outermost ticks.
std::string axes(Frame* f) {
  const auto xt = nice_ticks(f->xr.lo, f->xr.hi);
  f->xr.lo = std::min(f->xr.lo, xt.front());
  f->xr.hi = std::max(f->xr.hi, xt.back());
  const auto yt = y_ticks(f);
  const PlotOptions& o = f->opt;
  std::string s = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" "
      "font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"{0}\" height=\"{1}\" fill=\"white\"/>\n",
      f->total_width(), o.height);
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
  s += fmt::format("<text x=\"{}\" y=\"16\" text-anchor=\"middle\" font-size=\"13\">{}</text>\n",
                   f->total_width() / 2, xml_escape(o.title));
  s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n",
                   (kMarginLeft + o.width - kMarginRight) / 2, o.height - 8, xml_escape(o.x_label));
  s += fmt::format("<text transform=\"translate(14,{}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
                   (kMarginTop + o.height - kMarginBottom) / 2, xml_escape(o.y_label));
  return s;
}

// Long labels are cut to what the legend's width holds (the full text is in the report's tables).
std::string fit_label(const std::string& label) {
  const std::size_t room = static_cast<std::size_t>((kLegendMaxWidth - 36) / kLegendCharWidth);
  return label.size() <= room ? label : label.substr(0, room - 3) + "...";
}

// The legend, right of the plot frame; as many entries as fit the height are drawn, then "... and K more".
std::string legend(const std::vector<LegendEntry>& entries, const Frame& f) {
  std::string s;
  const double x = f.opt.width + 4;
  const std::size_t room = static_cast<std::size_t>(std::max(1, (f.opt.height - kMarginTop - 8) / 14));
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const double y = kMarginTop + 10 + 14.0 * static_cast<double>(i);
    if (i + 1 == room && entries.size() > room) {
      s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\">... and {} more</text>\n", x, y, entries.size() - i);
      break;
    }
    const LegendEntry& e = entries[i];
    using K = LegendEntry::Kind;
    if (e.kind == K::kLine || e.kind == K::kDashed)
      s += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"{}\" stroke-width=\"2\"{}/>",
                       x, y - 4, x + 18, y - 4, e.colour, e.kind == K::kDashed ? " stroke-dasharray=\"4 3\"" : "");
    else if (e.kind == K::kMarker || e.kind == K::kRing)
      s += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3.5\" fill=\"{}\" stroke=\"{}\"/>", x + 9, y - 4,
                       e.kind == K::kRing ? "none" : e.colour, e.kind == K::kRing ? e.colour : "none");
    s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\">{}</text>\n", e.kind == K::kText ? x : x + 22, y,
                     xml_escape(fit_label(e.label)));
  }
  return s;
}

const char* const kReferenceColour = "#777";
const char* const kVerticalColour = "#B8860B";

std::string reference_lines(const Frame& f) {
  std::string s;
  const PlotOptions& o = f.opt;
  for (const ReferenceLine& r : o.reference_lines) {
    const double y = f.py(r.value);
    if (!std::isfinite(y)) continue;
    s += fmt::format("<line x1=\"{}\" y1=\"{:.1f}\" x2=\"{}\" y2=\"{:.1f}\" stroke=\"{}\" stroke-dasharray=\"4 3\"/>\n",
                     kMarginLeft, y, o.width - kMarginRight, y, kReferenceColour);
  }
  for (const ReferenceLine& r : o.vertical_lines)
    s += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2}\" stroke=\"{3}\" stroke-dasharray=\"4 3\"/>\n",
                     f.px(r.value), kMarginTop, o.height - kMarginBottom, kVerticalColour);
  return s;
}

// Legend entries of the reference lines (one per distinct label) and the note.
void reference_legend(const PlotOptions& o, std::vector<LegendEntry>* entries) {
  std::vector<std::string> seen;
  auto add = [&](const ReferenceLine& r, const char* colour) {
    const std::string label = r.label.empty() ? "reference " + tick_label(r.value) : r.label;
    if (std::find(seen.begin(), seen.end(), label) != seen.end()) return;
    seen.push_back(label);
    entries->push_back({LegendEntry::Kind::kDashed, colour, label});
  };
  for (const ReferenceLine& r : o.reference_lines) add(r, kReferenceColour);
  for (const ReferenceLine& r : o.vertical_lines) add(r, kVerticalColour);
  if (!o.legend_note.empty()) entries->push_back({LegendEntry::Kind::kText, "", o.legend_note});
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
  std::vector<LegendEntry> entries;
  for (std::size_t k = 0; k < series.size(); ++k) {
    const Series& s = series[k];
    if (s.x.size() != s.y.size())
      throw InputError("plot \"" + options.title + "\": series \"" + s.label + "\" has " +
                       std::to_string(s.x.size()) + " x values and " + std::to_string(s.y.size()) + " y values");
    for (double v : s.x) f.xr.add(v);
    for (double v : s.y) f.add_y(v);
    entries.push_back({LegendEntry::Kind::kLine, kPalette[k % 8], s.label});
  }
  if (entries.size() > options.max_legend_entries) {
    const std::size_t more = entries.size() - options.max_legend_entries + 1;
    entries.resize(options.max_legend_entries - 1);
    entries.push_back({LegendEntry::Kind::kText, "", "... and " + std::to_string(more) + " more series"});
  }
  for (const ReferenceLine& r : options.reference_lines) f.add_y(r.value);
  for (const ReferenceLine& r : options.vertical_lines) f.xr.add(r.value);
  reference_legend(options, &entries);
  f.xr.finish();
  f.yr.finish();
  f.legend_w = legend_width(entries);
  std::string svg = axes(&f);  // first: it extends the ranges to the ticks
  svg += reference_lines(f);
  for (std::size_t k = 0; k < series.size(); ++k) {
    const Series& s = series[k];
    // Thin long series to at most ~2 points per pixel column: the picture is the same, the file much smaller.
    const std::size_t stride = std::max<std::size_t>(1, s.x.size() / (2 * static_cast<std::size_t>(options.width)));
    std::string path;
    bool pen_down = false;
    for (std::size_t i = 0; i < s.x.size(); i += stride) {
      const double y = f.py(s.y[i]);
      if (!std::isfinite(s.x[i]) || !std::isfinite(y)) {
        pen_down = false;
        continue;
      }
      path += fmt::format("{}{:.1f},{:.1f} ", pen_down ? "L" : "M", f.px(s.x[i]), y);
      pen_down = true;
    }
    svg += fmt::format("<path d=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\"/>\n", path, kPalette[k % 8]);
  }
  return svg + legend(entries, f) + "</svg>\n";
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
  std::vector<LegendEntry> entries;
  bool any_unstable = false;
  for (std::size_t k = 0; k < sets.size(); ++k) entries.push_back({LegendEntry::Kind::kMarker, kPalette[k % 8], sets[k].first});
  for (const auto& [label, ev] : sets)
    for (Eigen::Index i = 0; i < ev.size(); ++i) any_unstable |= discrete ? std::abs(ev(i)) >= 1.0 : ev(i).real() >= 0.0;
  if (any_unstable) entries.push_back({LegendEntry::Kind::kMarker, "#FF0000", discrete ? "|z| >= 1" : "Re >= 0"});
  entries.push_back({LegendEntry::Kind::kDashed, "#666", discrete ? "unit circle" : "imaginary axis"});
  f.legend_w = legend_width(entries);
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
  for (std::size_t k = 0; k < sets.size(); ++k) {
    const Eigen::VectorXcd& ev = sets[k].second;
    for (Eigen::Index i = 0; i < ev.size(); ++i) {
      const bool stable = discrete ? std::abs(ev(i)) < 1.0 : ev(i).real() < 0.0;
      svg += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3.5\" fill=\"{}\" stroke=\"{}\"/>\n",
                         f.px(ev(i).real()), f.py(ev(i).imag()), stable ? kPalette[k % 8] : "#FF0000",
                         stable ? "none" : "#000");
    }
  }
  return svg + legend(entries, f) + "</svg>\n";
}

namespace {

constexpr double kNeutralMatch = 1e-9;  // an eigenvalue is the listed neutral one when they agree this closely

bool is_neutral(const std::complex<double>& z, const std::vector<std::complex<double>>& neutral) {
  return std::any_of(neutral.begin(), neutral.end(), [&](const auto& n) { return std::abs(z - n) <= kNeutralMatch; });
}

}  // namespace

std::string unit_circle_margin_plot(const Eigen::VectorXcd& eigenvalues,
                                    const std::vector<std::complex<double>>& neutral, const PlotOptions& options) {
  std::vector<std::complex<double>> z;
  for (Eigen::Index i = 0; i < eigenvalues.size(); ++i)
    if (std::isfinite(eigenvalues(i).real()) && std::isfinite(eigenvalues(i).imag())) z.push_back(eigenvalues(i));
  std::sort(z.begin(), z.end(), [](const auto& a, const auto& b) { return std::abs(a) > std::abs(b); });
  PlotOptions o = options;
  o.log_y = true;
  Frame f{o, {}, {}};
  f.xr.add(1.0);
  f.xr.add(static_cast<double>(std::max<std::size_t>(z.size(), 2)));
  for (const auto& e : z)
    if (!is_neutral(e, neutral)) f.add_y(1.0 - std::abs(e));
  f.xr.finish();
  f.yr.finish();
  std::vector<LegendEntry> entries{{LegendEntry::Kind::kMarker, kPalette[0], "stable mode: 1 - |z| > 0"}};
  bool any_neutral = false, any_unstable = false;
  for (const auto& e : z) {
    const bool n = is_neutral(e, neutral);
    any_neutral |= n;
    any_unstable |= !n && std::abs(e) >= 1.0;
  }
  if (any_neutral) entries.push_back({LegendEntry::Kind::kRing, "#000", "neutral mode (|z| = 1, allowed by semistability)"});
  if (any_unstable) entries.push_back({LegendEntry::Kind::kMarker, "#FF0000", "|z| >= 1, not neutral: unstable"});
  f.legend_w = legend_width(entries);
  std::string svg = axes(&f);
  for (std::size_t i = 0; i < z.size(); ++i) {
    const double margin = 1.0 - std::abs(z[i]);
    const bool n = is_neutral(z[i], neutral), on_floor = n || !(margin > 0.0);
    const double y = on_floor ? f.y_floor_px() : f.py(margin);
    svg += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3.5\" fill=\"{}\" stroke=\"{}\"/>\n",
                       f.px(static_cast<double>(i + 1)), y, n ? "none" : on_floor ? "#FF0000" : kPalette[0],
                       n ? "#000" : "none");
  }
  return svg + legend(entries, f) + "</svg>\n";
}

}  // namespace mcv::reports

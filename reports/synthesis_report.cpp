#include "reports/synthesis_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <filesystem>
#include <iterator>

#include "core/error.h"

namespace mcv::reports {

namespace {

constexpr const char* kNotAvailable = "not available";
constexpr const char* kNone = "-";  // a cell that does not apply

// --- plain-text helpers ----------------------------------------------------------------------------------------

std::string or_not_available(const std::string& s) { return s.empty() ? kNotAvailable : s; }

std::string replace_all(std::string s, const std::string& what, const std::string& with) {
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + with.size())) s.replace(p, what.size(), with);
  return s;
}

std::string normalize_newlines(const std::string& s) { return replace_all(replace_all(s, "\r\n", "\n"), "\r", "\n"); }

std::string join(const std::vector<std::string>& parts, const std::string& sep) {
  std::string out;
  for (std::size_t i = 0; i < parts.size(); ++i) out += (i ? sep : "") + parts[i];
  return out;
}

std::vector<std::string> split_lines(const std::string& s) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  for (auto p = s.find('\n'); p != std::string::npos; p = s.find('\n', start)) {
    lines.push_back(s.substr(start, p - start));
    start = p + 1;
  }
  if (start < s.size()) lines.push_back(s.substr(start));
  return lines;
}

// --- JSON helpers that never throw -----------------------------------------------------------------------------

const Json* field(const Json& j, const char* key) {
  if (!j.is_object()) return nullptr;
  const auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

// Any JSON value as compact text: numbers via format_number, null as "not available", arrays as [a, b].
std::string json_text(const Json& j) {
  switch (j.type()) {
    case Json::value_t::null: return kNotAvailable;
    case Json::value_t::boolean: return j.get<bool>() ? "true" : "false";
    case Json::value_t::number_integer: return std::to_string(j.get<std::int64_t>());
    case Json::value_t::number_unsigned: return std::to_string(j.get<std::uint64_t>());
    case Json::value_t::number_float: return format_number(j.get<double>());
    case Json::value_t::string: return j.get<std::string>();
    case Json::value_t::array: {
      std::vector<std::string> parts;
      for (const Json& e : j) parts.push_back(json_text(e));
      return "[" + join(parts, ", ") + "]";
    }
    case Json::value_t::object: {
      std::vector<std::string> parts;
      for (auto it = j.begin(); it != j.end(); ++it) parts.push_back(it.key() + ": " + json_text(it.value()));
      return "{" + join(parts, ", ") + "}";
    }
    default: return j.dump();
  }
}

std::string field_text(const Json& j, const char* key, const std::string& missing = kNone) {
  const Json* f = field(j, key);
  return f ? json_text(*f) : missing;
}

// As field_text, with a floating-point value rounded for a table cell (table_number).
std::string field_rounded(const Json& j, const char* key, const std::string& missing = kNone) {
  const Json* f = field(j, key);
  if (f && f->is_number_float()) return table_number(f->get<double>());
  return f ? json_text(*f) : missing;
}

// --- the document model both renderings share ------------------------------------------------------------------

enum class Tone { kPlain, kGood, kBad, kUnsure };

Tone status_tone(const std::string& status) {
  if (status == "certified" || status == "succeeded") return Tone::kGood;
  if (status == "refuted" || status == "failed") return Tone::kBad;
  if (status == "inconclusive") return Tone::kUnsure;
  return Tone::kPlain;
}

struct Cell {
  std::string text;  // may contain line breaks
  Tone tone = Tone::kPlain;
  Cell(std::string t, Tone k = Tone::kPlain) : text(std::move(t)), tone(k) {}  // NOLINT: implicit from text
  Cell(const char* t, Tone k = Tone::kPlain) : text(t), tone(k) {}             // NOLINT
};
using Row = std::vector<Cell>;

struct Figure {
  std::string title;
  std::string svg;   // empty when the plot could not be drawn ...
  std::string note;  // ... and then this says why
};

// The blocks a report is made of; Markdown and HTML implement them.
class Document {
 public:
  virtual ~Document() = default;
  virtual void heading(int level, const std::string& text) = 0;
  virtual void paragraph(const std::string& text) = 0;
  virtual void table(const std::vector<std::string>& header, const std::vector<Row>& rows) = 0;
  virtual void bullets(const std::vector<std::string>& items) = 0;
  virtual void code(const std::string& text, const std::string& language) = 0;
  // A possibly long text: shown in full (HTML, folded) or its first kMarkdownProblemLines lines (Markdown).
  virtual void long_text(const std::string& label, const std::string& text) = 0;
  virtual void figures(const std::vector<Figure>& figures) = 0;
  virtual std::string finish() = 0;
};

// Markdown prose from outside: '<' becomes an entity so no raw HTML reaches a viewer, and a line that would open a
// code fence (``` or ~~~ after at most three spaces) gets its first character backslash-escaped so it cannot
// swallow the rest of the report. Code itself stays verbatim inside fences longer than its backtick runs.
std::string md_text(const std::string& s) {
  std::vector<std::string> lines = split_lines(replace_all(normalize_newlines(s), "<", "&lt;"));
  for (std::string& line : lines) {
    const std::size_t i = line.find_first_not_of(' ');
    if (i <= 3 && (line.compare(i, 3, "```") == 0 || line.compare(i, 3, "~~~") == 0)) line.insert(i, "\\");
  }
  return join(lines, "\n");
}

std::string md_inline(const std::string& s) { return replace_all(md_text(s), "\n", " "); }

std::string md_cell(const std::string& s) {
  std::string out;
  for (char c : replace_all(normalize_newlines(s), "<", "&lt;")) {
    if (c == '\\' || c == '|') out += '\\';
    out += c;
  }
  return replace_all(out, "\n", "<br>");
}

// A fence longer than the longest backtick run inside, so the content cannot close it.
std::string md_fence(const std::string& s) {
  std::size_t longest = 0, run = 0;
  for (char c : s) {
    run = c == '`' ? run + 1 : 0;
    longest = std::max(longest, run);
  }
  return std::string(std::max<std::size_t>(3, longest + 1), '`');
}

class MarkdownDocument : public Document {
 public:
  void heading(int level, const std::string& text) override {
    out_ += std::string(static_cast<std::size_t>(level), '#') + " " + md_inline(text) + "\n\n";
  }
  void paragraph(const std::string& text) override { out_ += md_text(text) + "\n\n"; }
  void table(const std::vector<std::string>& header, const std::vector<Row>& rows) override {
    std::string sep = "|";
    out_ += "|";
    for (const auto& h : header) {
      out_ += " " + md_cell(h) + " |";
      sep += " --- |";
    }
    out_ += "\n" + sep + "\n";
    for (const Row& row : rows) {
      out_ += "|";
      for (std::size_t i = 0; i < header.size(); ++i) out_ += " " + (i < row.size() ? md_cell(row[i].text) : "") + " |";
      out_ += "\n";
    }
    out_ += "\n";
  }
  void bullets(const std::vector<std::string>& items) override {
    for (const auto& item : items) out_ += "- " + replace_all(md_text(item), "\n", "\n  ") + "\n";
    out_ += "\n";
  }
  void code(const std::string& text, const std::string& language) override {
    const std::string body = normalize_newlines(text);
    const std::string fence = md_fence(body);
    out_ += fence + language + "\n" + body + (body.empty() || body.back() == '\n' ? "" : "\n") + fence + "\n\n";
  }
  void long_text(const std::string& label, const std::string& text) override {
    std::vector<std::string> lines = split_lines(normalize_newlines(text));
    const std::size_t total = lines.size();
    const std::size_t shown = std::min<std::size_t>(total, kMarkdownProblemLines);
    lines.resize(shown);
    std::string head = label + " (" + std::to_string(total) + (total == 1 ? " line" : " lines");
    if (shown < total) head += ", the first " + std::to_string(shown) + " shown; all of it is in report.html";
    paragraph(head + "):");
    code(join(lines, "\n"), "text");
  }
  void figures(const std::vector<Figure>& figures) override {
    paragraph("Markdown has no inline SVG: these plots are drawn in report.html.");
    std::vector<std::string> items;
    for (const Figure& f : figures) items.push_back(f.svg.empty() ? f.title + " (" + f.note + ")" : f.title);
    bullets(items);
  }
  std::string finish() override { return out_; }

 private:
  std::string out_;
};

std::string html_text(const std::string& s) { return replace_all(xml_escape(normalize_newlines(s)), "\n", "<br>"); }

const char* tone_class(Tone t) {
  switch (t) {
    case Tone::kGood: return " class=\"good\"";
    case Tone::kBad: return " class=\"bad\"";
    case Tone::kUnsure: return " class=\"unsure\"";
    default: return "";
  }
}

constexpr const char* kCss =
    "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;line-height:1.4}"
    "table{border-collapse:collapse;margin:0.5em 0 1em}"
    "th,td{border:1px solid #bbb;padding:3px 8px;text-align:left;vertical-align:top}"
    "th{background:#eee}"
    "td.good{background:#d4edda}td.bad{background:#f8d7da}td.unsure{background:#fff3cd}"
    "pre{background:#f6f6f6;border:1px solid #ddd;padding:0.6em;overflow-x:auto}"
    "p.text{white-space:pre-wrap}"
    "figure{margin:1em 0}figcaption{font-size:0.9em;color:#555}"
    "details{margin:0.3em 0}summary{cursor:pointer}";

class HtmlDocument : public Document {
 public:
  explicit HtmlDocument(const std::string& title) {
    out_ = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" + xml_escape(title) +
           "</title>\n<style>" + kCss + "</style>\n</head>\n<body>\n";
  }
  void heading(int level, const std::string& text) override {
    out_ += fmt::format("<h{0}>{1}</h{0}>\n", level, xml_escape(replace_all(normalize_newlines(text), "\n", " ")));
  }
  void paragraph(const std::string& text) override {
    out_ += "<p class=\"text\">" + xml_escape(normalize_newlines(text)) + "</p>\n";
  }
  void table(const std::vector<std::string>& header, const std::vector<Row>& rows) override {
    out_ += "<table>\n<tr>";
    for (const auto& h : header) out_ += "<th>" + html_text(h) + "</th>";
    out_ += "</tr>\n";
    for (const Row& row : rows) {
      out_ += "<tr>";
      for (std::size_t i = 0; i < header.size(); ++i) {
        if (i < row.size())
          out_ += std::string("<td") + tone_class(row[i].tone) + ">" + html_text(row[i].text) + "</td>";
        else
          out_ += "<td></td>";
      }
      out_ += "</tr>\n";
    }
    out_ += "</table>\n";
  }
  void bullets(const std::vector<std::string>& items) override {
    out_ += "<ul>\n";
    for (const auto& item : items) out_ += "<li>" + html_text(item) + "</li>\n";
    out_ += "</ul>\n";
  }
  void code(const std::string& text, const std::string& language) override {
    out_ += "<pre><code class=\"language-" + xml_escape(language) + "\">" + xml_escape(normalize_newlines(text)) +
            "</code></pre>\n";
  }
  void long_text(const std::string& label, const std::string& text) override {
    const std::vector<std::string> lines = split_lines(normalize_newlines(text));
    const std::string first = lines.empty() ? "" : lines.front();
    out_ += "<details>\n<summary>" + xml_escape(label) + ": " + xml_escape(first) + "</summary>\n<pre>" +
            xml_escape(normalize_newlines(text)) + "</pre>\n</details>\n";
  }
  void figures(const std::vector<Figure>& figures) override {
    for (const Figure& f : figures) {
      if (f.svg.empty()) {
        paragraph(f.title + ": " + f.note);
        continue;
      }
      out_ += "<figure>\n" + f.svg + "<figcaption>" + xml_escape(f.title) + "</figcaption>\n</figure>\n";
    }
  }
  std::string finish() override { return out_ + "</body>\n</html>\n"; }

 private:
  std::string out_;
};

// --- sections --------------------------------------------------------------------------------------------------

void header_section(const SynthesisReport& r, Document& d) {
  d.heading(1, r.task_name + ": synthesis report");
  d.table({"Item", "Value"},
          {{"Task file", or_not_available(r.task_file)},
           {"Designer", or_not_available(r.designer)},
           {"Mode", or_not_available(r.mode)},
           {"Toolkit version", or_not_available(r.version)},
           {"Created", or_not_available(r.created)},
           {"Verdict", Cell(or_not_available(r.verdict), r.exit_code == 0 ? Tone::kGood : Tone::kBad)},
           {"Exit code", std::to_string(r.exit_code)}});
  d.heading(2, "Task");
  d.paragraph(r.task_description.empty() ? "No task description given." : r.task_description);
}

// The sampled statistics of one obligation, one line per statistics object (prefixed by its kind when several).
struct SampleCells {
  std::string samples = kNone, passed = kNone, beta = kNone, epsilon = kNone;
};

SampleCells sample_cells(const Json& obligation) {
  std::vector<std::pair<std::string, const Json*>> stats;
  if (const Json* ev = field(obligation, "evidence"); ev && ev->is_object()) {
    const std::string suffix = "statistics";
    for (auto it = ev->begin(); it != ev->end(); ++it) {
      const std::string& k = it.key();
      if (it->is_object() && k.size() >= suffix.size() && k.compare(k.size() - suffix.size(), suffix.size(), suffix) == 0) {
        std::string kind = k.substr(0, k.size() - suffix.size());
        if (!kind.empty() && kind.back() == '_') kind.pop_back();
        stats.emplace_back(kind, &*it);
      }
    }
  }
  SampleCells c;
  if (stats.empty()) {
    const Json* settings = field(obligation, "settings");
    if (settings && field(*settings, "samples")) {
      c.samples = field_text(*settings, "samples");
      c.beta = field_text(*settings, "beta");
    }
    return c;
  }
  std::vector<std::string> samples, passed, beta, epsilon;
  for (const auto& [kind, s] : stats) {
    const std::string prefix = stats.size() > 1 && !kind.empty() ? kind + ": " : "";
    samples.push_back(prefix + field_text(*s, "samples"));
    passed.push_back(prefix + field_text(*s, "passed"));
    beta.push_back(prefix + field_text(*s, "beta"));
    const Json* eps = field(*s, "epsilon");
    epsilon.push_back(prefix + (eps == nullptr ? kNone : eps->is_null() ? "no bound" : field_rounded(*s, "epsilon")));
  }
  c.samples = join(samples, "\n");
  c.passed = join(passed, "\n");
  c.beta = join(beta, "\n");
  c.epsilon = join(epsilon, "\n");
  return c;
}

void counterexample_block(const std::string& name, const Json& cex, Document& d) {
  d.heading(3, "Counterexample: " + name);
  if (!cex.is_object()) {
    d.paragraph(json_text(cex));
    return;
  }
  std::vector<Row> rows;
  const char* const known[] = {"initial_state", "time", "value", "what", "state"};
  for (const char* k : known)
    if (const Json* f = field(cex, k)) rows.push_back({k, json_text(*f)});
  for (auto it = cex.begin(); it != cex.end(); ++it)
    if (std::find_if(std::begin(known), std::end(known), [&](const char* k) { return it.key() == k; }) ==
        std::end(known))
      rows.push_back({it.key(), json_text(it.value())});
  d.table({"Field", "Value"}, rows);
}

void set_table(const Json& set, Document& d) {
  const Json* names = field(set, "coordinates");
  const Json* lo = field(set, "lower");
  const Json* hi = field(set, "upper");
  if (names && lo && hi && names->is_array() && lo->is_array() && hi->is_array() && names->size() == lo->size() &&
      lo->size() == hi->size()) {
    std::vector<Row> rows;
    for (std::size_t i = 0; i < names->size(); ++i)
      rows.push_back({json_text((*names)[i]), json_text((*lo)[i]), json_text((*hi)[i])});
    d.table({"Coordinate", "Lower", "Upper"}, rows);
  } else {
    d.paragraph("The set's ranges are not stated in the certificate: " + json_text(set));
  }
}

// The sets the sampled claims drew from (settings.initial_set), each with its ranges per coordinate and the claims
// that drew from it (stream and seed): a sampled bound holds only over exactly that set.
void sampled_sets_section(const Json& obs, Document& d) {
  std::vector<std::pair<const Json*, std::vector<std::string>>> sets;
  for (const Json& ob : obs) {
    const Json* st = field(ob, "settings");
    const Json* s = st ? field(*st, "initial_set") : nullptr;
    if (!s || !s->is_object()) continue;
    auto it = std::find_if(sets.begin(), sets.end(), [&](const auto& e) { return *e.first == *s; });
    if (it == sets.end()) it = sets.insert(sets.end(), {s, {}});
    const Json* stream = field(*st, "stream");
    it->second.push_back(field_text(ob, "name", kNotAvailable) + ": " + field_text(*st, "samples") + " samples, " +
                         (stream ? json_text(*stream) + " stream, " : std::string()) + "seed " + field_text(*st, "seed"));
  }
  if (sets.empty()) return;
  d.heading(3, "Sampled sets");
  for (std::size_t k = 0; k < sets.size(); ++k) {
    const Json& set = *sets[k].first;
    d.paragraph((sets.size() > 1 ? "Set " + std::to_string(k + 1) + ": " : std::string()) +
                std::string(sets.size() > 1 ? "sampled" : "Sampled") + " claims draw i.i.d. uniform states of this set (" + field_text(set, "kind", kNotAvailable) +
                "); their bounds hold for that distribution over exactly this set, not outside it.");
    set_table(set, d);
    d.bullets(sets[k].second);
  }
}

void not_run_section(const SynthesisReport& r, Document& d) {
  if (r.obligations_not_run.empty()) return;
  d.heading(3, "Obligations that did not run");
  std::vector<Row> rows;
  for (const ObligationNotRun& o : r.obligations_not_run) rows.push_back({o.name, o.reason});
  d.table({"Obligation", "Why it did not run"}, rows);
}

void generalisation_section(const SynthesisReport& r, Document& d) {
  if (r.generalisation.empty() && r.generalisation_note.empty()) return;
  d.heading(3, "Generalisation ranges");
  if (!r.generalisation_note.empty()) d.paragraph(r.generalisation_note);
  std::vector<Row> rows;
  for (const GeneralisationRange& g : r.generalisation)
    rows.push_back({g.name, table_number(g.lower), table_number(g.upper),
                    g.exercised ? Cell("yes", Tone::kGood) : Cell("no", Tone::kUnsure)});
  if (!rows.empty()) d.table({"Range", "Lower", "Upper", "Exercised"}, rows);
}

void obligations_section(const SynthesisReport& r, Document& d) {
  d.heading(2, "Obligations");
  const Json& cert = r.certificate;
  if (!cert.is_object()) {
    d.paragraph("Certificate: not available.");
    not_run_section(r, d);
    generalisation_section(r, d);
  } else {
    const Json* obs = field(cert, "obligations");
    const std::size_t n = obs && obs->is_array() ? obs->size() : 0;
    d.paragraph("Certificate status: " + field_text(cert, "status", kNotAvailable) + " (" + std::to_string(n) +
                (n == 1 ? " obligation)." : " obligations)."));
    if (n > 0) {
      std::vector<Row> rows;
      for (const Json& ob : *obs) {
        const std::string status = field_text(ob, "status", kNotAvailable);
        const SampleCells s = sample_cells(ob);
        rows.push_back({field_text(ob, "name", kNotAvailable), Cell(status, status_tone(status)),
                        field_text(ob, "message", ""), s.samples, s.passed, s.beta, s.epsilon,
                        field_rounded(ob, "seconds")});
      }
      d.table({"Obligation", "Status", "Message", "Samples", "Passed", "Beta", "Epsilon", "Seconds"}, rows);
      for (const Json& ob : *obs)
        if (const Json* cex = field(ob, "counterexample"); cex && !cex->is_null())
          counterexample_block(field_text(ob, "name", kNotAvailable), *cex, d);
      sampled_sets_section(*obs, d);
    }
    not_run_section(r, d);
    generalisation_section(r, d);
    d.heading(3, "Hashes");
    d.table({"Hash", "SHA-256"}, {{"design_sha256", field_text(cert, "design_sha256", kNotAvailable)},
                                  {"task_sha256", field_text(cert, "task_sha256", kNotAvailable)}});
  }
  d.heading(3, "Independent check");
  const Json& ck = r.certificate_check;
  if (!ck.is_object()) {
    d.paragraph("Independent certificate check: not available.");
    return;
  }
  const Json* ok = field(ck, "ok");
  const Json* mismatches = field(ck, "mismatches");
  const Json* verified = field(ck, "verified");
  const auto items = [](const Json* list) {
    std::vector<std::string> out;
    if (list && list->is_array())
      for (const Json& e : *list) out.push_back(json_text(e));
    return out;
  };
  const std::vector<std::string> bad = items(mismatches), good = items(verified);
  const std::string verdict = ok && ok->is_boolean() ? (ok->get<bool>() ? "ok" : "failed") : kNotAvailable;
  d.paragraph("Independent certificate check: " + verdict + " (" + std::to_string(bad.size()) +
              (bad.size() == 1 ? " mismatch, " : " mismatches, ") + std::to_string(good.size()) +
              " items recomputed and agreed).");
  if (!bad.empty()) {
    d.paragraph("Mismatches:");
    d.bullets(bad);
  }
  if (!good.empty()) {
    d.paragraph("Recomputed and agreed:");
    d.bullets(good);
  }
}

void execution_section(const SynthesisReport& r, Document& d) {
  d.heading(2, "Execution");
  d.paragraph(or_not_available(r.execution));
  const Json& s = r.success;
  if (!s.is_object()) {
    d.paragraph("Success check: not available.");
    return;
  }
  const std::string status = field_text(s, "status", kNotAvailable);
  d.paragraph("Success check: " + status + ".");
  const Json* checks = field(s, "checks");
  if (!checks || !checks->is_array() || checks->empty()) {
    d.paragraph("No success checks listed.");
    return;
  }
  std::vector<Row> rows;
  for (const Json& c : *checks) {
    const Json* passed = field(c, "passed");
    Cell p(kNotAvailable);
    if (passed && passed->is_boolean()) p = passed->get<bool>() ? Cell("yes", Tone::kGood) : Cell("no", Tone::kBad);
    rows.push_back({field_text(c, "name", kNotAvailable), p, field_rounded(c, "value"), field_rounded(c, "threshold"),
                    field_text(c, "detail", "")});
  }
  d.table({"Check", "Passed", "Value", "Threshold", "Detail"}, rows);
}

bool drawable(const TimeSeriesPlot& p) {
  for (const Series& s : p.series)
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i)
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) return true;
  return false;
}

Figure time_series_figure(const TimeSeriesPlot& p) {
  PlotOptions o;
  o.title = p.title;
  o.x_label = p.x_label;
  o.y_label = p.y_label;
  o.log_y = p.log_y;
  o.legend_note = p.legend_note;
  const auto finite_line = [](const ReferenceLine& l) { return std::isfinite(l.value); };
  std::copy_if(p.reference_lines.begin(), p.reference_lines.end(), std::back_inserter(o.reference_lines), finite_line);
  std::copy_if(p.vertical_lines.begin(), p.vertical_lines.end(), std::back_inserter(o.vertical_lines), finite_line);
  try {
    return {p.title, line_plot(p.series, o), ""};
  } catch (const InputError& e) {
    return {p.title, "", std::string("not drawn: ") + e.what()};
  }
}

bool finite(const std::complex<double>& z) { return std::isfinite(z.real()) && std::isfinite(z.imag()); }

std::string complex_text(const std::complex<double>& z) {
  if (z.imag() == 0.0) return format_number(z.real());
  const std::string im = format_number(std::abs(z.imag()));
  return format_number(z.real()) + (z.imag() < 0 ? " - " : " + ") + im + "i";
}

// One plot per time domain holding every non-empty set of that domain (non-finite eigenvalues are listed, not drawn).
void eigenvalue_figures(const std::vector<EigenvalueSet>& sets, std::vector<Figure>* figures) {
  for (const bool discrete : {false, true}) {
    std::vector<std::pair<std::string, Eigen::VectorXcd>> group;
    for (const EigenvalueSet& s : sets) {
      if (s.discrete != discrete) continue;
      std::vector<std::complex<double>> keep;
      for (Eigen::Index i = 0; i < s.values.size(); ++i)
        if (finite(s.values(i))) keep.push_back(s.values(i));
      if (keep.empty()) continue;
      group.emplace_back(s.label, Eigen::Map<Eigen::VectorXcd>(keep.data(), static_cast<Eigen::Index>(keep.size())));
    }
    if (group.empty()) continue;
    PlotOptions o;
    o.title = discrete ? "Eigenvalues, discrete time (stable: |z| < 1)" : "Eigenvalues, continuous time (stable: Re < 0)";
    o.x_label = "real part";
    o.y_label = "imaginary part";
    o.width = 420;
    o.height = 360;
    figures->push_back({o.title, eigenvalue_plot(group, discrete, o), ""});
  }
  for (const EigenvalueSet& s : sets) {
    if (!s.discrete || s.values.size() == 0) continue;
    PlotOptions o;
    o.title = "Zoom near z = 1: " + s.label + ", distance to the unit circle per mode";
    o.x_label = "mode (sorted by |z|, largest first)";
    o.y_label = "1 - |z| (log scale)";
    figures->push_back({o.title, unit_circle_margin_plot(s.values, s.neutral, o), ""});
  }
}

std::string eigenvalue_line(const EigenvalueSet& s) {
  std::string line = s.label + (s.discrete ? " (discrete time): " : " (continuous time): ");
  if (s.values.size() == 0) return line + "no eigenvalues";
  double worst = -INFINITY;
  std::vector<std::string> parts;
  for (Eigen::Index i = 0; i < s.values.size(); ++i) {
    const std::complex<double> z = s.values(i);
    const double v = s.discrete ? std::abs(z) : z.real();
    worst = std::isnan(v) || std::isnan(worst) ? NAN : std::max(worst, v);
    parts.push_back(complex_text(z));
  }
  line += (s.discrete ? "spectral radius " : "spectral abscissa ") + format_number(worst) + "; eigenvalues " +
          join(parts, ", ");
  if (!s.neutral.empty()) {
    std::vector<std::string> n;
    for (const auto& z : s.neutral) n.push_back(complex_text(z));
    line += "; neutral modes allowed by semistability (|z| = 1 along a manifold of equilibria): " + join(n, ", ");
  }
  return line;
}

void plots_section(const SynthesisReport& r, Document& d) {
  d.heading(2, "Plots");
  std::vector<Figure> figures;
  for (const TimeSeriesPlot& p : r.plots)
    if (drawable(p)) figures.push_back(time_series_figure(p));
  eigenvalue_figures(r.eigenvalues, &figures);
  for (const TimeSeriesPlot& p : r.sampled)
    if (drawable(p)) figures.push_back(time_series_figure(p));
  if (figures.empty())
    d.paragraph("No plots.");
  else
    d.figures(figures);
  if (!r.eigenvalues.empty()) {
    d.heading(3, "Eigenvalues");
    std::vector<std::string> lines;
    for (const EigenvalueSet& s : r.eigenvalues) lines.push_back(eigenvalue_line(s));
    d.bullets(lines);
  }
}

void design_section(const SynthesisReport& r, Document& d) {
  d.heading(2, "Design");
  if (r.design_text.empty())
    d.paragraph("Design text: not available.");
  else
    d.code(r.design_text, "python");
}

// Tokens and time per dialogue, with a total row, and what the designer's service changed (designer_notes).
void designer_cost_table(const SynthesisReport& r, Document& d) {
  DesignerCost total;
  std::vector<Row> rows;
  const auto tokens = [](bool reported, long long n) { return reported ? std::to_string(n) : std::string(kNone); };
  const auto row = [&](const std::string& name, const DesignerCost& c) {
    return Row{name, std::to_string(c.requests), fmt::format("{:.2f}", c.seconds),
               tokens(c.tokens_reported, c.prompt_tokens), tokens(c.tokens_reported, c.completion_tokens),
               tokens(c.reasoning_reported, c.reasoning_tokens)};
  };
  for (const DialogueRecord& g : r.dialogues) {
    rows.push_back(row(or_not_available(g.name), g.cost));
    total.requests += g.cost.requests;
    total.seconds += g.cost.seconds;
    total.tokens_reported = total.tokens_reported || g.cost.tokens_reported;
    total.reasoning_reported = total.reasoning_reported || g.cost.reasoning_reported;
    total.prompt_tokens += g.cost.prompt_tokens;
    total.completion_tokens += g.cost.completion_tokens;
    total.reasoning_tokens += g.cost.reasoning_tokens;
  }
  rows.push_back(row("total", total));
  d.table({"Dialogue", "Answers", "Designer time (s)", "Prompt tokens", "Completion tokens", "Reasoning tokens"},
          rows);
  if (!total.tokens_reported) d.paragraph(std::string("Tokens: not reported by the designer (") + kNone + ").");
  if (!r.designer_notes.empty()) {
    d.paragraph("How the designer's answers were obtained:");
    d.bullets(r.designer_notes);
  }
}

// One row per answer of every dialogue (issue 15): the findings the answer replied to, the steps its code
// changed (compared with the designer's previous answer, and where different with the last accepted design),
// and the verdict after it.
void repair_rounds_section(const SynthesisReport& r, Document& d) {
  d.heading(2, "Repair rounds");
  std::vector<Row> rows;
  const auto listed = [](const std::vector<std::string>& v, const char* none) {
    return v.empty() ? std::string(none) : join(v, "; ");
  };
  for (const DialogueRecord& g : r.dialogues)
    for (const RepairRound& rr : g.repair_rounds) {
      std::string changed = rr.steps_changed.empty() ? std::string("none") : join(rr.steps_changed, ", ");
      if (rr.changed_from_accepted != rr.steps_changed)
        changed += " (from the last accepted design: " +
                   (rr.changed_from_accepted.empty() ? std::string("none") : join(rr.changed_from_accepted, ", ")) +
                   ")";
      rows.push_back(Row{or_not_available(g.name), std::to_string(rr.round),
                         listed(rr.findings_sent, "none (the opening)"), changed, rr.verdict});
    }
  if (rows.empty()) {
    d.paragraph("No rounds recorded.");
    return;
  }
  d.paragraph("Per answer: the findings the designer had been sent before it, the steps whose code it changed "
              "(step texts compared with its previous answer) and the toolkit's verdict after it.");
  d.table({"Dialogue", "Round", "Findings sent", "Steps changed", "Verdict after"}, rows);
}

void dialogues_section(const SynthesisReport& r, Document& d) {
  d.heading(2, "Dialogues");
  if (r.dialogues.empty()) {
    d.paragraph("No dialogues recorded.");
    return;
  }
  designer_cost_table(r, d);
  for (const DialogueRecord& g : r.dialogues) {
    d.heading(3, "Dialogue: " + or_not_available(g.name));
    d.paragraph("Rounds: " + std::to_string(g.rounds) + " (answers requested: the first turn and its reflections).");
    d.paragraph("Accepted steps: " + (g.accepted_steps.empty() ? std::string("none") : join(g.accepted_steps, ", ")) +
                ".");
    if (g.problems.empty()) {
      d.paragraph("Problems fed back: none.");
    } else {
      d.paragraph("Problems fed back (" + std::to_string(g.problems.size()) + "), in order:");
      for (std::size_t i = 0; i < g.problems.size(); ++i) d.long_text("Problem " + std::to_string(i + 1), g.problems[i]);
    }
    d.heading(4, "Summary");
    d.paragraph(g.summary.empty() ? "No summary." : g.summary);
  }
}

void closing_sections(const SynthesisReport& r, Document& d) {
  d.heading(2, "What was not checked");
  if (r.checks_not_run.empty())
    d.paragraph("nothing listed");
  else
    d.bullets(r.checks_not_run);
  d.heading(2, "Files");
  if (r.files.empty())
    d.paragraph("none listed");
  else
    d.bullets(r.files);
}

std::string render(const SynthesisReport& r, Document& d) {
  header_section(r, d);
  obligations_section(r, d);
  execution_section(r, d);
  plots_section(r, d);
  design_section(r, d);
  repair_rounds_section(r, d);
  dialogues_section(r, d);
  closing_sections(r, d);
  return d.finish();
}

}  // namespace

std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{:.6g}", v);
}

std::string table_number(double v) {
  if (!std::isfinite(v)) return format_number(v);
  return fmt::format("{:.4g}", v);
}

std::string render_markdown(const SynthesisReport& r) {
  MarkdownDocument d;
  return render(r, d);
}

std::string render_html(const SynthesisReport& r) {
  HtmlDocument d(r.task_name + ": synthesis report");
  return render(r, d);
}

void write_synthesis_report(const std::string& dir, const SynthesisReport& r) {
  // Render first: a rendering failure must not leave one file new and the other stale.
  const std::string md = render_markdown(r);
  const std::string html = render_html(r);
  make_directories(dir);
  const std::filesystem::path base(dir);
  write_file_atomic((base / "report.md").string(), md);
  write_file_atomic((base / "report.html").string(), html);
}

}  // namespace mcv::reports

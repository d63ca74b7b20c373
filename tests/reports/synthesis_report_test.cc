#include "reports/synthesis_report.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/error.h"

namespace mcv::reports {
namespace {

namespace fs = std::filesystem;

int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::vector<std::string> lines_of(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (auto p = s.find('\n'); p != std::string::npos; p = s.find('\n', start)) {
    out.push_back(s.substr(start, p - start));
    start = p + 1;
  }
  if (start < s.size()) out.push_back(s.substr(start));
  return out;
}

// Markdown with every fenced code block removed (a fence closes on a line of at least as many backticks).
std::string outside_code(const std::string& md) {
  std::string out, fence;
  for (const std::string& line : lines_of(md)) {
    const std::size_t ticks = line.find_first_not_of('`');
    const std::size_t run = ticks == std::string::npos ? line.size() : ticks;
    if (fence.empty() && run >= 3) {
      fence = line.substr(0, run);
    } else if (!fence.empty() && run >= fence.size() && line.find_first_not_of('`') == std::string::npos) {
      fence.clear();
    } else if (fence.empty()) {
      out += line + "\n";
    }
  }
  return out;
}

// Column delimiters of a GFM table row: pipes not escaped by an odd number of backslashes.
int unescaped_pipes(const std::string& row) {
  int n = 0;
  for (std::size_t i = 0; i < row.size(); ++i) {
    if (row[i] != '|') continue;
    std::size_t backslashes = 0;
    for (std::size_t j = i; j > 0 && row[j - 1] == '\\'; --j) ++backslashes;
    if (backslashes % 2 == 0) ++n;
  }
  return n;
}

// Every markup tag "<...>" of an HTML text (escaped outside text has no '<' left to open one).
std::vector<std::string> tags(const std::string& html) {
  std::vector<std::string> out;
  for (auto p = html.find('<'); p != std::string::npos; p = html.find('<', p + 1))
    out.push_back(html.substr(p, html.find('>', p) - p + 1));
  return out;
}

// The one line of `text` that contains `what` (fails the test when there is none).
std::string line_with(const std::string& text, const std::string& what) {
  for (const std::string& line : lines_of(text))
    if (contains(line, what)) return line;
  ADD_FAILURE() << "no line contains \"" << what << "\"";
  return "";
}

const double kBeta = 1e-6;
const double kEpsilon500 = std::log(1.0 / kBeta) / 500.0;  // the scenario bound ln(1/beta)/N for N = 500

Json statistics(int samples, int passed, Json epsilon) {
  return Json{{"samples", samples}, {"passed", passed}, {"seed", 7}, {"beta", kBeta}, {"confidence", 1.0 - kBeta},
              {"epsilon", epsilon}};
}

// A report as the pipeline fills it after a refuted plant check, with outside text that tries to break out.
SynthesisReport sample_report() {
  SynthesisReport r;
  r.task_name = "balance";
  r.task_file = "tasks/balance.yaml";
  r.task_description = "Hold the pole upright from 0.1 rad.\nKeep the cart within 0.5 m & the torques < 30 N m.";
  r.designer = "builtin: rule-based offline designer (no LLM)";
  r.mode = "full";
  r.version = "0.4.0";
  r.created = "2026-12-13T03:00:00Z";
  r.verdict = "refuted: plant_stability";
  r.exit_code = 1;
  r.design_text = "# step task_model\nA = [[0, 1], [9.81, 0]]\nnote = \"<script>alert(1)</script>\"\n";
  Json riccati{{"name", "riccati"}, {"status", "certified"}, {"message", "residual 1e-15"},
               {"evidence", {{"residual_rel", 1e-15}}}, {"settings", Json::object()}, {"seconds", 0.0012}};
  Json plant{{"name", "plant_stability"},
             {"status", "refuted"},
             {"message", "spectral radius 1.0375 | above 1\nat the sampled-data map"},
             {"counterexample",
              {{"initial_state", {0.1, -0.25, 0.0, 3.5}}, {"time", 0.0}, {"value", 1.0375},
               {"what", "eigenvalue 1.0375 of the one-period map lies outside the unit circle"}}},
             {"evidence", Json::object()},
             {"settings", Json::object()},
             {"seconds", 0.25}};
  Json invariance{{"name", "safety_invariance"},
                  {"status", "certified"},
                  {"message", "no violation in 500 sampled trajectories"},
                  {"evidence", {{"statistics", statistics(500, 500, kEpsilon500)}}},
                  {"settings", {{"samples", 500}, {"seed", 7}, {"beta", kBeta}}},
                  {"seconds", 1.5}};
  Json region{{"name", "region_of_attraction"},
              {"status", "inconclusive"},
              {"message", "<script>alert('message')</script> 3 of 200 trajectories did not converge"},
              {"evidence",
               {{"level_statistics", statistics(64, 64, 0.215867)},
                {"trajectory_statistics", statistics(200, 197, nullptr)}}},
              {"settings", {{"samples", 200}, {"seed", 7}, {"beta", kBeta}}},
              {"seconds", 3.0}};
  r.certificate = Json{{"status", "refuted"},
                       {"design_sha256", "d3519ab0c2f1"},
                       {"task_sha256", "7ac01f55e9b2"},
                       {"obligations", {riccati, plant, invariance, region}}};
  r.certificate_check = Json{{"ok", false},
                             {"mismatches", {"plant_stability: stored spectral radius 1.0375 but recomputed 1.04"}},
                             {"verified", {"design_sha256", "riccati: residual recomputed (1e-15)"}}};
  r.success = Json{{"status", "failed"},
                   {"checks",
                    {{{"name", "pole_upright"}, {"passed", false}, {"value", 0.31}, {"threshold", 0.05},
                      {"detail", "final |angle| = 0.31 rad (limit 0.05)"}},
                     {{"name", "cart_bounded"}, {"passed", true}, {"value", 0.12}, {"threshold", 0.5},
                      {"detail", "max |x| = 0.12 m"}}}}};
  r.execution = "executed 10 s at 1000 Hz on Simbody: completed";
  r.plots = {TimeSeriesPlot{"Task state", "t (s)", "state", {Series{"angle <rad>", {0, 1, 2}, {0.1, 0.05, 0.0}}}, {{0.05, "band"}}},
             TimeSeriesPlot{"Torques", "t (s)", "N m", {Series{"tau_1", {0, 1, 2}, {1, -2, 0.5}}}, {}}};
  Eigen::VectorXcd cl(2), phi(2);
  cl << std::complex<double>(-1, 2), std::complex<double>(-1, -2);
  phi << std::complex<double>(1.0375, 0), std::complex<double>(0.5, 0);
  r.eigenvalues = {{"A - B K (model)", cl, false}, {"one-period map (plant)", phi, true}};
  r.sampled = {TimeSeriesPlot{"Sampled trajectories: pole angle", "t (s)", "rad",
                              {Series{"sample 0", {0, 1}, {0.1, 0.0}}, Series{"sample 1", {0, 1}, {-0.1, 0.01}}}, {}}};
  DialogueRecord strategy;
  strategy.name = "strategy";
  strategy.rounds = 2;
  strategy.accepted_steps = {"task_model", "task_controller"};
  strategy.problems = {"line 3, column 5: unknown variable \"Bq\" <script>alert(2)</script>"};
  strategy.summary = "LQR on the linearised cart-pole.\n<script>alert('summary')</script>\n```\nnot a fence\n";
  r.dialogues = {strategy};
  r.checks_not_run = {"collision avoidance: the task has no obstacles"};
  r.files = {"design.mcv", "certificate.json", "transcript.jsonl"};
  return r;
}

TEST(SynthesisReport, BothRenderingsCarryEveryObligationStatusAndTheVerdict) {
  const SynthesisReport r = sample_report();
  for (const std::string& out : {render_markdown(r), render_html(r)}) {
    EXPECT_TRUE(contains(out, "balance: synthesis report"));
    EXPECT_TRUE(contains(out, "refuted: plant_stability"));
    for (const char* name : {"riccati", "plant_stability", "safety_invariance", "region_of_attraction"})
      EXPECT_TRUE(contains(out, name)) << name;
    for (const char* status : {"certified", "refuted", "inconclusive"}) EXPECT_TRUE(contains(out, status)) << status;
    EXPECT_TRUE(contains(out, "d3519ab0c2f1"));
    EXPECT_TRUE(contains(out, "7ac01f55e9b2"));
    EXPECT_TRUE(contains(out, "stored spectral radius 1.0375 but recomputed 1.04"));  // the check's mismatch
    EXPECT_TRUE(contains(out, "pole_upright"));
    EXPECT_TRUE(contains(out, "executed 10 s at 1000 Hz on Simbody: completed"));
    EXPECT_TRUE(contains(out, "collision avoidance: the task has no obstacles"));
    EXPECT_TRUE(contains(out, "certificate.json"));
  }
}

TEST(SynthesisReport, SectionsComeInTheSameOrderInBothRenderings) {
  const SynthesisReport r = sample_report();
  const std::vector<std::string> order = {"synthesis report", "Task file", "Hold the pole", "Obligations",
                                          "Independent check", "Execution", "Plots", "Design", "Dialogues",
                                          "What was not checked", "Files"};
  for (const std::string& out : {render_markdown(r), render_html(r)}) {
    std::size_t last = 0;
    for (const std::string& what : order) {
      const std::size_t p = out.find(what, last);
      ASSERT_NE(p, std::string::npos) << what;
      last = p;
    }
  }
}

TEST(SynthesisReport, RefutedCounterexampleIsShownInFull) {
  const SynthesisReport r = sample_report();
  for (const std::string& out : {render_markdown(r), render_html(r)}) {
    EXPECT_TRUE(contains(out, "Counterexample: plant_stability"));
    EXPECT_TRUE(contains(out, "[0.1, -0.25, 0, 3.5]"));  // initial_state, every component
    EXPECT_TRUE(contains(out, "1.0375"));
    EXPECT_TRUE(contains(out, "eigenvalue 1.0375 of the one-period map lies outside the unit circle"));
    EXPECT_EQ(count(out, "Counterexample: "), 1);  // only the refuted obligation carries one
  }
}

TEST(SynthesisReport, SampledStatisticsUseTheVerifierKeys) {
  const SynthesisReport r = sample_report();
  const std::string md = render_markdown(r);
  const std::string row = line_with(md, "| safety_invariance |");
  EXPECT_TRUE(contains(row, "| 500 | 500 | 1e-06 | " + table_number(kEpsilon500) + " |")) << row;
  // Two statistics objects: one line each, named by their kind; a failed sample set has no bound.
  const std::string roa = line_with(md, "| region_of_attraction |");
  EXPECT_TRUE(contains(roa, "level: 64<br>trajectory: 200")) << roa;
  EXPECT_TRUE(contains(roa, "trajectory: 197")) << roa;
  EXPECT_TRUE(contains(roa, "trajectory: no bound")) << roa;
  const std::string html = render_html(r);
  EXPECT_TRUE(contains(html, table_number(kEpsilon500)));
  EXPECT_TRUE(contains(html, "level: 64<br>trajectory: 200"));
}

TEST(SynthesisReport, HtmlIsSelfContainedAndInjectedTextStaysInert) {
  SynthesisReport r = sample_report();
  r.task_name = "balance <script>x</script>";
  r.files.push_back("<script src=\"http://evil\"></script>");
  r.plots[0].title = "state <script>y</script>";
  const std::string html = render_html(r);
  EXPECT_EQ(lower(html).find("<script"), std::string::npos);
  EXPECT_TRUE(contains(html, "&lt;script&gt;alert(1)&lt;/script&gt;"));        // design text
  EXPECT_TRUE(contains(html, "&lt;script&gt;alert('summary')&lt;/script&gt;"));  // designer summary
  EXPECT_TRUE(contains(html, "&lt;script&gt;alert('message')&lt;/script&gt;"));  // obligation message
  EXPECT_TRUE(contains(html, "unknown variable &quot;Bq&quot;"));                 // problem fed back
  EXPECT_TRUE(contains(html, "0.5 m &amp; the torques &lt; 30 N m"));            // task description
  for (const std::string& tag : tags(html)) {  // no external resources: no tag links anything
    EXPECT_FALSE(contains(tag, "src=")) << tag;
    EXPECT_FALSE(contains(tag, "href=")) << tag;
    EXPECT_NE(tag.rfind("<link", 0), 0u) << tag;
  }
  // Two time series, one continuous and one discrete eigenvalue plot, the discrete one's zoom near z = 1, one
  // sampled plot: six inline SVGs.
  EXPECT_EQ(count(html, "<svg"), 6);
  EXPECT_EQ(count(html, "</svg>"), 6);
  for (const char* tag : {"table", "tr", "ul", "li", "pre", "details", "figure", "p", "h2", "h3"})
    EXPECT_EQ(count(html, std::string("<") + tag + ">") + count(html, std::string("<") + tag + " "),
              count(html, std::string("</") + tag + ">"))
        << tag;
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_TRUE(contains(html, "</html>"));
  // Status cells are coloured by class.
  EXPECT_TRUE(contains(html, "<td class=\"bad\">refuted</td>"));
  EXPECT_TRUE(contains(html, "<td class=\"good\">certified</td>"));
  EXPECT_TRUE(contains(html, "<td class=\"unsure\">inconclusive</td>"));
}

TEST(SynthesisReport, MarkdownEscapesTableCellsAndKeepsOutsideTextOutOfHtml) {
  SynthesisReport r = sample_report();
  r.verdict = "refuted | see \\| plant";  // a backslash before a pipe must not unescape it
  const std::string md = render_markdown(r);
  // Eight columns: nine delimiters on every row of the obligations table, the message's '|' and line break included.
  const std::string row = line_with(md, "| plant_stability |");
  EXPECT_EQ(unescaped_pipes(row), 9) << row;
  EXPECT_TRUE(contains(row, "1.0375 \\| above 1<br>at the sampled-data map")) << row;
  for (const char* name : {"| riccati |", "| safety_invariance |", "| region_of_attraction |"})
    EXPECT_EQ(unescaped_pipes(line_with(md, name)), 9) << name;
  EXPECT_EQ(unescaped_pipes(line_with(md, "| Verdict |")), 3);
  // Outside code blocks no raw tag survives; the design keeps its text verbatim inside its fence.
  EXPECT_EQ(lower(outside_code(md)).find("<script"), std::string::npos);
  EXPECT_TRUE(contains(md, "```python\n# step task_model\n"));
  EXPECT_TRUE(contains(md, "note = \"<script>alert(1)</script>\""));
  // The summary's stray fence is escaped, so it does not swallow the sections after it.
  EXPECT_TRUE(contains(md, "\\```\nnot a fence"));
  EXPECT_TRUE(contains(outside_code(md), "## What was not checked"));
  EXPECT_TRUE(contains(md, "Markdown has no inline SVG"));
  EXPECT_TRUE(contains(md, "- Task state"));
  EXPECT_EQ(count(md, "<svg"), 0);
}

TEST(SynthesisReport, CodeFenceOutgrowsBackticksInTheDesign) {
  SynthesisReport r = sample_report();
  r.design_text = "x = 1\n```\n<b>still code</b>\n";
  const std::string md = render_markdown(r);
  EXPECT_TRUE(contains(md, "````python\nx = 1\n```\n<b>still code</b>\n````\n"));
  EXPECT_FALSE(contains(outside_code(md), "<b>"));
}

TEST(SynthesisReport, NullFieldsRenderAsNotAvailable) {
  SynthesisReport r;
  r.task_name = "reach";
  r.verdict = "not certified: the designer gave no answer";
  r.exit_code = 4;
  for (const std::string& out : {render_markdown(r), render_html(r)}) {
    EXPECT_TRUE(contains(out, "Certificate: not available."));
    EXPECT_TRUE(contains(out, "Independent certificate check: not available."));
    EXPECT_TRUE(contains(out, "Success check: not available."));
    EXPECT_TRUE(contains(out, "Design text: not available."));
    EXPECT_TRUE(contains(out, "No plots."));
    EXPECT_TRUE(contains(out, "No dialogues recorded."));
    EXPECT_TRUE(contains(out, "nothing listed"));
    EXPECT_TRUE(contains(out, "not certified: the designer gave no answer"));
  }
}

TEST(SynthesisReport, MalformedEntriesAndNonFiniteNumbersDoNotThrow) {
  SynthesisReport r = sample_report();
  r.certificate = Json{{"obligations",
                        {Json::object(),
                         Json{{"name", "lonely"}},
                         Json{{"name", "odd_types"}, {"status", 3}, {"evidence", "text"}, {"settings", {1, 2}},
                              {"counterexample", "a plain string"}, {"seconds", nullptr}},
                         Json("not an object")}}};
  r.certificate_check = Json{{"mismatches", "not a list"}};
  r.success = Json{{"status", "failed"},
                   {"checks",
                    {{{"name", "drift"}, {"passed", false},
                      {"value", std::numeric_limits<double>::quiet_NaN()},
                      {"threshold", std::numeric_limits<double>::infinity()}},
                     Json{{"name", "missing_fields"}}}}};
  Eigen::VectorXcd ev(2);
  ev << std::complex<double>(std::numeric_limits<double>::quiet_NaN(), 0), std::complex<double>(-2, 0);
  r.eigenvalues = {{"broken", ev, false}};
  std::string md, html;
  ASSERT_NO_THROW(md = render_markdown(r));
  ASSERT_NO_THROW(html = render_html(r));
  for (const std::string& out : {md, html}) {
    EXPECT_TRUE(contains(out, "lonely"));
    EXPECT_TRUE(contains(out, "odd_types"));
    EXPECT_TRUE(contains(out, "a plain string"));
    EXPECT_TRUE(contains(out, "Certificate status: not available (4 obligations)."));
    EXPECT_TRUE(contains(out, "Independent certificate check: not available"));
    EXPECT_TRUE(contains(out, "spectral abscissa nan; eigenvalues nan, -2"));
  }
  const std::string drift = line_with(md, "| drift |");
  EXPECT_TRUE(contains(drift, "| no | nan | inf |")) << drift;
  EXPECT_EQ(unescaped_pipes(line_with(md, "| missing_fields |")), 6);
  // The NaN eigenvalue is listed but not drawn: no "nan" coordinate in the SVGs.
  for (std::size_t p = html.find("<svg"); p != std::string::npos; p = html.find("<svg", p + 1))
    EXPECT_FALSE(contains(html.substr(p, html.find("</svg>", p) - p), "nan"));
}

TEST(SynthesisReport, EmptyPlotsAreSkippedAndMalformedOnesExplained) {
  SynthesisReport r = sample_report();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.plots = {TimeSeriesPlot{"No series at all", "t", "y", {}, {}},
             TimeSeriesPlot{"Only NaN", "t", "y", {Series{"s", {0, 1}, {nan, nan}}}, {}},
             TimeSeriesPlot{"Mismatched", "t", "y", {Series{"s", {0, 1}, {0}}, Series{"ok", {0}, {1}}}, {}},
             TimeSeriesPlot{"Threshold not finite", "t", "y", {Series{"s", {0, 1}, {0, 1}}}, {{nan, "bad"}, {0.5, "half"}}}};
  r.eigenvalues.clear();
  r.sampled.clear();
  const std::string md = render_markdown(r), html = render_html(r);
  for (const std::string& out : {md, html}) {
    EXPECT_FALSE(contains(out, "No series at all"));
    EXPECT_FALSE(contains(out, "Only NaN"));
    EXPECT_TRUE(contains(out, "Mismatched"));
    EXPECT_TRUE(contains(out, "not drawn: plot &quot;Mismatched&quot;") || contains(out, "not drawn: plot \"Mismatched\""));
  }
  EXPECT_EQ(count(html, "<svg"), 1);  // only "Threshold not finite" is drawn, without its non-finite reference line
  const std::size_t svg = html.find("<svg");
  EXPECT_FALSE(contains(html.substr(svg, html.find("</svg>") - svg), "nan"));
  EXPECT_EQ(count(html, "stroke-dasharray"), 2);  // the finite reference line 0.5 and its legend entry
  EXPECT_TRUE(contains(html, ">half</text>"));
  EXPECT_FALSE(contains(html, ">bad</text>"));
}

TEST(SynthesisReport, LongProblemsAreFoldedInHtmlAndTruncatedInMarkdown) {
  SynthesisReport r = sample_report();
  std::string problem;
  for (int i = 1; i <= 50; ++i) problem += "problem line " + std::to_string(i) + " of 50\n";
  r.dialogues[0].problems.push_back(problem);
  const std::string md = render_markdown(r), html = render_html(r);
  EXPECT_TRUE(contains(md, "problem line " + std::to_string(kMarkdownProblemLines) + " of 50"));
  EXPECT_FALSE(contains(md, "problem line " + std::to_string(kMarkdownProblemLines + 1) + " of 50"));
  EXPECT_TRUE(contains(md, "Problem 2 (50 lines, the first 20 shown; all of it is in report.html)"));
  EXPECT_TRUE(contains(html, "problem line 50 of 50"));
  EXPECT_EQ(count(html, "<details>"), 2);  // one per problem fed back
  EXPECT_TRUE(contains(html, "<summary>Problem 2: problem line 1 of 50</summary>"));
  for (const std::string& out : {md, html}) {
    EXPECT_TRUE(contains(out, "Rounds: 2"));
    EXPECT_TRUE(contains(out, "task_model, task_controller"));
    EXPECT_TRUE(contains(out, "LQR on the linearised cart-pole."));
  }
}

class WriteSynthesisReport : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::path(::testing::TempDir()) /
            ("mcv_synthesis_report_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path root_;
};

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST_F(WriteSynthesisReport, WritesBothFilesIntoANewFolderAndNothingElse) {
  const SynthesisReport r = sample_report();
  const fs::path dir = root_ / "reports" / "balance";
  write_synthesis_report(dir.string(), r);
  EXPECT_EQ(read(dir / "report.md"), render_markdown(r));
  EXPECT_EQ(read(dir / "report.html"), render_html(r));
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"report.html", "report.md"}));  // no temporary files left behind
  // Rewriting replaces the files in place.
  SynthesisReport again = r;
  again.verdict = "certified and succeeded";
  write_synthesis_report(dir.string(), again);
  EXPECT_TRUE(contains(read(dir / "report.md"), "certified and succeeded"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 2);
}

TEST_F(WriteSynthesisReport, UnwritableFolderThrowsInputErrorNamingThePath) {
  const fs::path blocker = root_ / "blocker";
  std::ofstream(blocker) << "a regular file, not a folder";
  const std::string dir = (blocker / "out").string();
  try {
    write_synthesis_report(dir, sample_report());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), dir)) << e.what();
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(root_), fs::directory_iterator()), 1);  // only the blocker
}

}  // namespace
}  // namespace mcv::reports

namespace mcv::reports {
namespace {

TEST(SynthesisReport, StatesObligationsThatDidNotRunAndTheGeneralisationRanges) {
  SynthesisReport r = sample_report();
  r.obligations_not_run = {{"model_fidelity", "brought only by setup_linear_model, which this design does not use"}};
  r.generalisation = {{"pole_mass", 0.005, 0.05, false}};
  r.generalisation_note = "none of its generalisation ranges was exercised";
  for (const std::string& out : {render_markdown(r), render_html(r)}) {
    EXPECT_TRUE(contains(out, "Obligations that did not run"));
    EXPECT_TRUE(contains(out, "brought only by setup_linear_model"));
    EXPECT_TRUE(contains(out, "Generalisation ranges"));
    EXPECT_TRUE(contains(out, "pole_mass"));
    EXPECT_TRUE(contains(out, "none of its generalisation ranges was exercised"));
  }
}

TEST(SynthesisReport, TableNumbersAreRoundedAndNeutralModesNamed) {
  EXPECT_EQ(table_number(3.0123456), "3.012");
  EXPECT_EQ(table_number(0.000123456), "0.0001235");
  EXPECT_EQ(table_number(std::numeric_limits<double>::infinity()), "inf");
  SynthesisReport r = sample_report();
  r.certificate["obligations"][0]["seconds"] = 0.123456789;
  Eigen::VectorXcd phi(2);
  phi << std::complex<double>(1.0, 0), std::complex<double>(0.5, 0);
  r.eigenvalues = {{"one-period map (plant)", phi, true, {std::complex<double>(1.0, 0)}}};
  const std::string md = render_markdown(r), html = render_html(r);
  EXPECT_TRUE(contains(md, "| 0.1235 |"));
  EXPECT_FALSE(contains(md, "0.123457"));
  EXPECT_TRUE(contains(md, "neutral modes allowed by semistability"));
  EXPECT_TRUE(contains(html, "Zoom near z = 1"));
}

}  // namespace
}  // namespace mcv::reports

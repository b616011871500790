// report.html from an output folder, on the fixture of fixture.hpp.
#include <gtest/gtest.h>
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <algorithm>
#include <chrono>
#include <fstream>
#include <regex>
#include <tuple>
#include <utility>
#include <span>
#include <sstream>
#include <vector>

#include "fixture.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/atomic_file.hpp"
#include "tmls/io/las.hpp"
#include "tmls/report/child_process.hpp"
#include "tmls/report/cloud_views.hpp"
#include "tmls/report/figures.hpp"
#include "tmls/report/gnuplot.hpp"
#include "tmls/report/html_page.hpp"
#include "tmls/report/html_report.hpp"
#include "tmls/report/output_folder.hpp"

namespace fs = std::filesystem;
using namespace tmls::report;

namespace {

using fixture::slurp;
fs::path fresh_dir(const std::string& name) { return fixture::fresh_dir("test-report", name); }

bool have_gnuplot() { return Gnuplot().available(); }

// The first src= or href= value that is neither a data: URI nor a #fragment ("" if none).
std::string external_reference(const std::string& html) {
  for (const char* attr : {"src=", "href="}) {
    for (std::size_t pos = html.find(attr); pos != std::string::npos; pos = html.find(attr, pos + 1)) {
      std::size_t v = pos + std::string(attr).size();
      if (v < html.size() && (html[v] == '"' || html[v] == '\'')) ++v;
      const std::string value = html.substr(v, 12);
      if (value.rfind("data:", 0) != 0 && value.rfind("#", 0) != 0) return value;
    }
  }
  return "";
}

// A lighter cloud than the default, for speed under the sanitizers.
fixture::FixtureOptions light() {
  fixture::FixtureOptions o;
  o.profile_spacing_m = 0.2;
  o.points_per_profile = 240;
  return o;
}

}  // namespace

TEST(ReportHtml, EscapesText) {
  EXPECT_EQ(html_escape("<a href=\"x\">T&1's</a>"), "&lt;a href=&quot;x&quot;&gt;T&amp;1&#39;s&lt;/a&gt;");
  EXPECT_EQ(mm(0.01234), "12.3");
  EXPECT_EQ(mm(std::nan("")), "&ndash;");
}

TEST(ReportGnuplot, QuotesStringsAndWritesDatablocks) {
  EXPECT_EQ(gnuplot_quote("it's"), "'it''s'");
  EXPECT_EQ(gnuplot_quote("a\nb'; system('rm')"), "'ab''; system(''rm'')'");
  const std::string block = gnuplot_datablock("d", {{1.0, 2.0}, {3.5, std::nan("")}});
  EXPECT_EQ(block, "$d << EOD\n1 3.5\n2 NaN\nEOD\n");
}

TEST(ReportGnuplot, CleansSvgForInlining) {
  const std::string raw =
      "<?xml version=\"1.0\"?>\n<svg \n width=\"10\"\n xmlns=\"http://www.w3.org/2000/svg\"\n xmlns:xlink=\"http://www.w3.org/1999/xlink\"\n>"
      "<defs><path id='gpPt1'/></defs><use xlink:href='#gpPt1'/><rect fill=\"url(#grad)\"/>"
      "<g fill=\"none\" stroke=\"currentColor\">\n</g>\n<g stroke='black'><path d='M1,2'/></g></svg>";
  const std::string svg = clean_svg_for_html(raw, "f3-");
  EXPECT_EQ(svg.find("currentColor"), std::string::npos) << "an empty group is dropped";
  EXPECT_NE(svg.find("<g stroke='black'><path d='M1,2'/></g></svg>"), std::string::npos) << "the others kept";
  EXPECT_EQ(svg.find("http"), std::string::npos);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("id='f3-gpPt1'"), std::string::npos);
  EXPECT_NE(svg.find("href='#f3-gpPt1'"), std::string::npos);
  EXPECT_NE(svg.find("url(#f3-grad)"), std::string::npos);
}

TEST(ReportGnuplot, RendersSvgWithHostileTitle) {
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot not installed";
  const Gnuplot gp;
  std::string error;
  const std::string title = "T1'; system(\"touch /tmp/tmls-pwned\") #";
  const std::string svg = gp.svg("set title " + gnuplot_quote(title) + "\nplot sin(x) notitle\n", 300, 200, "p-", &error);
  ASSERT_FALSE(svg.empty()) << error;
  EXPECT_NE(svg.find("system"), std::string::npos);  // shown as text, not run
  EXPECT_FALSE(fs::exists("/tmp/tmls-pwned"));
}

// A child started ahead reads its input when finished; one that ended before reading
// it gives its own exit status and does not end this process (SIGPIPE: the input is
// larger than a pipe holds); one left unfinished is ended, not waited for.
TEST(ReportChildProcess, PendingChildTakesItsInputWhenFinished) {
  const fs::path dir = fresh_dir("pending");
  PendingChild cat({"cat"}, dir / "out.txt", {});
  ASSERT_TRUE(cat.started());
  const ChildResult r = cat.finish("load 'plots.gp'\n", 30.0);
  EXPECT_TRUE(r.started);
  EXPECT_FALSE(r.timed_out);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(slurp(dir / "out.txt"), "load 'plots.gp'\n");

  PendingChild gone({"sh", "-c", "exit 3"}, {}, {});
  ASSERT_TRUE(gone.started());
  const ChildResult g = gone.finish(std::string(std::size_t{1} << 20, 'x'), 30.0);
  EXPECT_TRUE(g.started);
  EXPECT_EQ(g.exit_code, 3);

  EXPECT_FALSE(PendingChild({"tmls-no-such-program"}, {}, {}).started());
  const auto t0 = std::chrono::steady_clock::now();
  {
    PendingChild sleeper({"sleep", "30"}, {}, {});
    ASSERT_TRUE(sleeper.started());
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 20.0);
}

// The reply pipe: the child's descriptor 3, read up to its first newline; a child that
// closes it, or ends, before a whole line gives nothing; one that never answers gives
// nothing after the timeout. The input sent ahead reaches the child before finish().
TEST(ReportChildProcess, ReplyPipeGivesTheFirstLineOnDescriptorThree) {
  PendingChild echo({"sh", "-c", "read a; echo \"got $a\" >&3; cat > /dev/null"}, {}, {}, true);
  ASSERT_TRUE(echo.started());
  ASSERT_TRUE(echo.send("hello\n"));
  std::string line;
  EXPECT_TRUE(echo.read_reply(line, 30.0));
  EXPECT_EQ(line, "got hello");
  EXPECT_FALSE(echo.read_reply(line, 1.0)) << "once only";
  EXPECT_EQ(echo.finish("", 30.0).exit_code, 0);

  PendingChild half({"sh", "-c", "printf 'no newline' >&3"}, {}, {}, true);
  ASSERT_TRUE(half.started());
  EXPECT_FALSE(half.read_reply(line, 30.0));
  EXPECT_TRUE(line.empty());

  PendingChild silent({"sleep", "30"}, {}, {}, true);
  ASSERT_TRUE(silent.started());
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(silent.read_reply(line, 0.3));
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(waited, 0.25);
  EXPECT_LT(waited, 10.0);

  PendingChild without({"true"}, {}, {});  // started without a reply pipe
  ASSERT_TRUE(without.started());
  EXPECT_FALSE(without.read_reply(line, 1.0));
}

// The check that gnuplot runs (its first plot process, asked for GPVAL_VERSION) gives
// the line `gnuplot --version` prints; a program that is no gnuplot is not available.
TEST(ReportGnuplot, VersionIsTheLineOfGnuplotVersion) {
  EXPECT_FALSE(Gnuplot("true").available());
  EXPECT_FALSE(Gnuplot("/nonexistent/gnuplot").available());
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot not installed";
  const fs::path dir = fresh_dir("version");
  const ChildResult r = run_child({"gnuplot", "--version"}, {}, dir / "version.txt", {}, 30.0);
  ASSERT_EQ(r.exit_code, 0);
  std::string expected = slurp(dir / "version.txt");
  while (!expected.empty() && (expected.back() == '\n' || expected.back() == '\r')) expected.pop_back();
  const Gnuplot gp;
  EXPECT_EQ(gp.version(), expected);
  std::string error;
  EXPECT_FALSE(gp.svg("plot sin(x) notitle\n", 300, 200, "v-", &error).empty()) << error;
}

TEST(ReportChainage, TicsInKilometreNotation) {
  const std::string tics = chainage_xtics(0.0, 260.0);
  EXPECT_NE(tics.find("'K0+050' 50"), std::string::npos) << tics;
  EXPECT_NE(tics.find("'K0+250' 250"), std::string::npos) << tics;
}

TEST(ReportGeometry, LateralIsPositiveToTheLeft) {
  // Heading north: left is west.
  EXPECT_NEAR(lateral_left_m(-1.0, 0.0, 0.0), 1.0, 1e-12);
  // Heading east: left is north.
  EXPECT_NEAR(lateral_left_m(0.0, 1.0, 90.0), 1.0, 1e-12);
}

TEST(ReportCloud, UnrolledAngleHasTheCrownAtZero) {
  EXPECT_NEAR(unrolled_angle_deg(180.0), 0.0, 1e-9);    // straight up
  EXPECT_NEAR(unrolled_angle_deg(90.0), -90.0, 1e-9);   // toward -y: the right wall
  EXPECT_NEAR(unrolled_angle_deg(-90.0), 90.0, 1e-9);   // the left wall
  EXPECT_NEAR(std::fabs(unrolled_angle_deg(0.0)), 180.0, 1e-9);  // straight down
}

namespace {

// v, then its neighbours one representable value below and above it, `steps` deep
// (toward `lo` and `hi`), in that order.
template <typename T>
void push_with_neighbours(std::vector<T>& out, T v, int steps, T lo, T hi) {
  T below = v, above = v;
  out.push_back(v);
  for (int k = 0; k < steps; ++k) {
    below = std::nextafter(below, lo);
    above = std::nextafter(above, hi);
    out.push_back(below);
    out.push_back(above);
  }
}

}  // namespace

// The builder takes each point's cells by runs of chainage and scan angle when the
// points carry their chainage; from the track it places them point by point, with each
// cell's own arithmetic. On a track whose chainage is its time (0 to 8 s, 0 to 8 m) both
// see the same chainages (f = t / 8 and 8 f are exact), so every view must come out the same, also for points on and
// one float beside every column, row and near-map edge and the ends of the section's
// (1 +- 3 m) and the mark's (1.5 +- 1 m) reach, and angles outside [-180, 180].
// A request over a straight track from (0, 0, 0) heading north at 1 m/s for `length_m`.
CloudViewRequest straight_north(double length_m) {
  CloudViewRequest req;
  req.track.time_s = {0.0, length_m};
  req.track.chainage_m = {0.0, length_m};
  req.track.east_m = {0.0, 0.0};
  req.track.north_m = {0.0, length_m};
  req.track.height_m = {0.0, 0.0};
  req.track.heading_deg = {0.0, 0.0};
  return req;
}

// The views of `points` gathered twice, in chunks of `chunk` points: by the runs of
// cells (CloudViewBuilder's fast path) and point by point.
std::pair<CloudViews, CloudViews> views_by_runs_and_by_point(const CloudViewRequest& req,
                                                             const std::vector<tmls::LasPoint>& points,
                                                             std::size_t chunk) {
  CloudViewBuilder by_runs(req, points.size(), true);
  CloudViewBuilder by_point(req, points.size(), false);
  for (std::size_t i = 0; i < points.size(); i += chunk) {
    const std::span<const tmls::LasPoint> part(points.data() + i, std::min(chunk, points.size() - i));
    by_runs.add(part);
    by_point.add(part);
  }
  return {by_runs.finish(), by_point.finish()};
}

// Two rasters cell for cell the same (NaN where the other is NaN), with at least
// `min_filled` cells that are not NaN.
void expect_same_raster(const Raster& x, const Raster& y, const char* what, std::size_t min_filled) {
  ASSERT_EQ(x.width, y.width) << what;
  ASSERT_EQ(x.height, y.height) << what;
  ASSERT_EQ(x.value.size(), y.value.size()) << what;
  std::size_t filled = 0;
  for (std::size_t i = 0; i < x.value.size(); ++i) {
    const float u = x.value[i], v = y.value[i];
    ASSERT_TRUE((std::isnan(u) && std::isnan(v)) || u == v) << what << " cell " << i << ": " << u << " " << v;
    filled += !std::isnan(u);
  }
  EXPECT_GE(filled, min_filled) << what;
}

TEST(ReportCloud, RunsGiveTheCellsOfEachPoint) {
  CloudViewRequest req = straight_north(8.0);
  req.section_chainages_m = {1.0};
  req.section_thickness_m = 0.05;
  req.zoom_from_m = 2.0;
  req.zoom_to_m = 2.5;
  req.targets.push_back({"C1", "check", "ok", 0.3, 1.5, 2.0, 1.5});
  req.overview_columns = 1100;

  std::vector<double> chainages;
  auto around = [&](double c) { push_with_neighbours(chainages, c, 3, -1.0, 9.0); };
  for (int i = 0; i <= 160; ++i) around(i * 0.05);       // overview columns (160 of 5 cm)
  for (int i = 0; i <= 25; ++i) around(2.0 + i * 0.02);  // zoom columns (25 of 2 cm)
  for (int i = 6; i <= 22; ++i) around(-3.0 + i * 0.5);  // near-map cells (0.5 m from -3 m), reach ends
  for (int i = 0; i < 2000; ++i) chainages.push_back(i / 250.0);
  std::sort(chainages.begin(), chainages.end());
  chainages.erase(std::remove_if(chainages.begin(), chainages.end(), [](double c) { return c < 0.0 || c > 8.0; }),
                  chainages.end());
  std::vector<float> angles;
  auto around_angle = [&](float a) { push_with_neighbours(angles, a, 2, -1000.0f, 1000.0f); };
  for (int j = -90; j <= 90; ++j) around_angle(2.0f * j);  // row edges: unrolled -180 + 2k
  for (float a : {1e-30f, -1e-30f, 1e-6f, 200.0f, -200.0f, 1000.0f, std::nanf("")}) angles.push_back(a);

  std::vector<tmls::LasPoint> points;
  std::size_t k = 0;
  for (double c : chainages) {
    for (int repeat = 0; repeat < 3; ++repeat) {
      tmls::LasPoint p;
      p.gps_time = c;
      p.chainage_m = c;
      p.scan_angle_deg = angles[k % angles.size()];
      p.intensity = static_cast<std::uint16_t>((k * 7919) % 65536);
      // On the lining of a 2.5 m tube about the track, so that some fall in the slice
      // and near the target.
      const double a = 0.37 * static_cast<double>(k);
      p.x = 2.5 * std::cos(a);
      p.y = c + 0.01 * std::sin(3.0 * a);
      p.z = 2.5 * std::sin(a);
      if (k % 50 == 0) {
        p.x = 0.3 + 0.001 * static_cast<double>(k % 7);
        p.z = 2.0;
      }
      points.push_back(p);
      ++k;
    }
  }
  for (std::size_t i = 0; i < points.size(); i += 97) points[i].chainage_m = std::nan("");  // from the track

  const auto [a, b] = views_by_runs_and_by_point(req, points, 333);
  ASSERT_TRUE(a.available);
  EXPECT_EQ(a.points_used, points.size());
  EXPECT_EQ(a.points_used, b.points_used);
  expect_same_raster(a.overview, b.overview, "overview", a.overview.value.size() / 4);
  expect_same_raster(a.zoom, b.zoom, "zoom", a.zoom.value.size() / 4);
  EXPECT_EQ(a.overview.width, 160);
  EXPECT_EQ(a.zoom.width, 25);
  ASSERT_EQ(a.sections.size(), 1u);
  ASSERT_EQ(b.sections.size(), 1u);
  EXPECT_GT(a.sections[0].points, 10u);
  EXPECT_EQ(a.sections[0].points, b.sections[0].points);
  expect_same_raster(a.sections[0].image, b.sections[0].image, "section", 10);
  ASSERT_EQ(a.marks.size(), 1u);
  ASSERT_EQ(b.marks.size(), 1u);
  EXPECT_EQ(a.marks[0].angle_deg, b.marks[0].angle_deg);
  EXPECT_EQ(a.marks[0].distance_m, b.marks[0].distance_m);
}

// Profiles as a scanner gives them: the angle sweeps slowly, so that many points in a
// row fall in one cell (summed by the runs before they go to it), the chunks cut
// through such runs, and a few points placed from the track come in between.
TEST(ReportCloud, RunsSumTheCellsOfLongSweeps) {
  CloudViewRequest req = straight_north(4.0);
  req.zoom_from_m = 1.0;
  req.zoom_to_m = 1.5;
  req.overview_columns = 1100;
  std::vector<tmls::LasPoint> points;
  std::size_t k = 0;
  for (int profile = 0; profile < 400; ++profile) {
    const double c = 0.01 * profile;
    for (int i = 0; i < 1800; ++i, ++k) {
      tmls::LasPoint p;
      p.gps_time = c;
      p.chainage_m = k % 1013 == 0 ? std::nan("") : c;
      p.scan_angle_deg = -180.0f + 0.2f * static_cast<float>(i);
      p.intensity = static_cast<std::uint16_t>((k * 7919) % 65536);
      p.y = c;
      p.z = 2.5;
      points.push_back(p);
    }
  }
  const auto [a, b] = views_by_runs_and_by_point(req, points, 1000);
  ASSERT_TRUE(a.available);
  EXPECT_EQ(a.points_used, points.size());
  expect_same_raster(a.overview, b.overview, "overview", a.overview.value.size() / 2 + 1);
  expect_same_raster(a.zoom, b.zoom, "zoom", a.zoom.value.size() / 2 + 1);
}

TEST(ReportFolder, ReadsTheFixture) {
  const fs::path dir = fresh_dir("read");
  auto o = light();
  o.cloud = false;
  fixture::write_fixture_output(dir, o);
  const OutputFolder f = read_output_folder(dir);
  EXPECT_TRUE(f.report.is_object());
  EXPECT_GT(f.trajectory.rows(), 1000u);
  ASSERT_EQ(f.targets.size(), 8u);
  const auto& c1 = f.targets[2];
  EXPECT_EQ(c1.id, "C1");
  EXPECT_NEAR(c1.chainage_m, 0.45 * 260.0, 0.01);
  EXPECT_FALSE(f.targets[7].found());  // C3 not found: empty numbers
  EXPECT_EQ(f.targets[3].reason, "residual 62 mm > 3 sigma");
  // cloud/ is absent (a run with --no-cloud): that is not a problem to report.
  EXPECT_TRUE(f.problems.empty()) << f.problems.front();
}

TEST(ReportFolder, ThinsLongFiles) {
  const fs::path dir = fresh_dir("thin");
  auto o = light();
  o.cloud = false;
  fixture::write_fixture_output(dir, o);
  const OutputFolder f = read_output_folder(dir, 500);
  EXPECT_LT(f.trajectory.rows(), 1200u);
  // The last epoch is kept.
  EXPECT_NEAR(f.trajectory.column("time_s")->back(), 1000.0 + 284.0, 0.051);
}

// With a stride, the rows kept (every third and the last) hold what every row's
// reading gives them; of the rows between, only the number of fields is checked.
TEST(ReportFolder, StrideKeepsTheValuesOfTheRowsKept) {
  const fs::path dir = fresh_dir("stride");
  std::string text = "# comment\ntime_s,id,value\n";
  for (int i = 0; i <= 10; ++i) text += fmt::format("{},T{},{}\n", 0.1 * i, i, i == 5 ? "" : fmt::format("{:.7f}", 1.0 / (i + 1)));
  fixture::fixture_write(dir / "t.csv", text);
  const CsvTable all = read_csv_table(dir / "t.csv");
  const CsvTable some = read_csv_table(dir / "t.csv", 3);
  ASSERT_EQ(all.rows(), 11u);
  ASSERT_EQ(some.rows(), 5u);  // rows 0, 3, 6, 9 and the last, 10
  ASSERT_EQ(some.names, all.names);
  const std::size_t kept[] = {0, 3, 6, 9, 10};
  for (std::size_t c = 0; c < all.columns.size(); ++c) {
    for (std::size_t r = 0; r < 5; ++r) {
      const double u = some.columns[c][r], v = all.columns[c][kept[r]];
      EXPECT_TRUE((std::isnan(u) && std::isnan(v)) || u == v) << all.names[c] << " row " << kept[r];
    }
  }
  EXPECT_TRUE(std::isnan(some.column("id")->back()));       // text: not a number
  EXPECT_EQ(some.column("value")->back(), 0.0909091);        // the last row's text, 1/11 to 7 decimals

  // The last row is read even when the stride leaves it out: a text there fails.
  fixture::fixture_write(dir / "last.csv", "time_s,value\n1,2\n2,3\n3,x\n");
  EXPECT_THROW(read_csv_table(dir / "last.csv", 2), tmls::InputError);
  // A row left out with a field too many still fails; one with a text value there does not.
  fixture::fixture_write(dir / "fields.csv", "time_s,value\n1,2\n2,3,4\n3,4\n");
  EXPECT_THROW(read_csv_table(dir / "fields.csv", 2), tmls::InputError);
  fixture::fixture_write(dir / "between.csv", "time_s,value\n1,2\n2,x\n3,4\n");
  EXPECT_THROW(read_csv_table(dir / "between.csv", 1), tmls::InputError);
  EXPECT_EQ(read_csv_table(dir / "between.csv", 2).column("value")->back(), 4.0);
}

// The tables as ReportAhead reads them while the evaluation writes deviations.csv:
// that file only after the call that says it is there, the others before.
TEST(ReportFolder, DeviationsReadAfterTheirCall) {
  const fs::path dir = fresh_dir("deviations_later");
  auto o = light();
  o.cloud = false;
  fixture::write_fixture_output(dir, o);
  const OutputFolder whole = read_output_folder(dir);
  const fs::path deviations = dir / "diagnostics" / "deviations.csv";
  const fs::path later = dir / "deviations.later";
  fs::rename(deviations, later);
  int calls = 0;
  const OutputFolder t = read_output_tables(dir, 20000, true, [&] {
    ++calls;
    fs::rename(later, deviations);
  });
  EXPECT_EQ(calls, 1);
  EXPECT_TRUE(t.table_problems.empty());
  ASSERT_TRUE(t.deviations.loaded);
  EXPECT_EQ(t.deviations.columns, whole.deviations.columns);
  EXPECT_EQ(t.trajectory.rows(), whole.trajectory.rows());
  EXPECT_EQ(t.error_states.columns, whole.error_states.columns);
  // Without the call, deviations.csv is read at once: here, missing (not a problem).
  fs::rename(deviations, later);
  const OutputFolder none = read_output_tables(dir, 20000, true);
  EXPECT_FALSE(none.deviations.loaded);
  EXPECT_TRUE(none.table_problems.empty());
}

TEST(ReportFolder, ProblemsInFileOrderThoughReadOnTwoThreads) {
  // trajectory.csv is read on a thread of its own, the diagnostics meanwhile: the
  // problems still come in the order of the files, the same on every run.
  const fs::path dir = fresh_dir("order");
  auto o = light();
  o.cloud = false;
  fixture::write_fixture_output(dir, o);
  fixture::fixture_write(dir / "trajectory.csv", "time_s,chainage_m\n1.0,2.0\n2.0,x\n");  // text after a number
  fs::remove(dir / "diagnostics/dead_reckoning.csv");
  fs::remove(dir / "diagnostics/roll.csv");
  const OutputFolder f = read_output_folder(dir);
  ASSERT_EQ(f.problems.size(), 3u);
  EXPECT_EQ(f.problems[0].rfind("trajectory.csv: unreadable", 0), 0u) << f.problems[0];
  EXPECT_EQ(f.problems[1], "diagnostics/dead_reckoning.csv: missing");
  EXPECT_EQ(f.problems[2], "diagnostics/roll.csv: missing");
  EXPECT_FALSE(f.trajectory.loaded);
  EXPECT_TRUE(f.error_states.loaded);
}

TEST(ReportCloud, FindsTargetsSectionsAndRingJoints) {
  const fs::path dir = fresh_dir("cloud");
  auto o = light();
  o.length_m = 60.0;
  o.profile_spacing_m = 0.05;
  o.points_per_profile = 360;
  const auto json = fixture::write_fixture_output(dir, o);
  const OutputFolder f = read_output_folder(dir);
  ASSERT_EQ(f.tiles.size(), 2u);
  CloudViewRequest req;
  req.track = track_line(f.trajectory);
  const auto& c1 = f.targets[2];
  ASSERT_EQ(c1.id, "C1");
  req.targets.push_back({c1.id, c1.role, c1.status, c1.east_m - c1.d_east_m, c1.north_m - c1.d_north_m,
                         c1.height_m - c1.d_height_m, c1.chainage_m});
  req.section_chainages_m = {c1.chainage_m};
  req.zoom_from_m = 20.0;
  req.zoom_to_m = 30.0;
  const CloudViews v = build_cloud_views(f.tiles, req);
  ASSERT_TRUE(v.available);
  EXPECT_TRUE(v.chainage_from_tiles);
  EXPECT_EQ(v.points_read, json["points"]["out"].get<std::uint64_t>());
  EXPECT_EQ(v.points_used, v.points_read);
  ASSERT_EQ(v.marks.size(), 1u);
  EXPECT_NEAR(v.marks[0].angle_deg, 65.0, 1.5);  // C1 on the left wall
  ASSERT_EQ(v.sections.size(), 1u);
  const Raster& s = v.sections[0].image;
  // The lining: points about 2.75 m from the axis, 1.9 m above the rail.
  EXPECT_LT(s.x0, -2.6);
  EXPECT_GT(s.x0 + s.width * s.dx, 2.6);
  EXPECT_GT(s.y0 + s.height * s.dy, 1.9 + 2.6);
  // Ring joints every 1.2 m are darker than the lining between them, in the zoom.
  const Raster& z = v.zoom;
  ASSERT_FALSE(z.empty());
  auto column_mean = [&](double chainage) {
    const int i = static_cast<int>((chainage - z.x0) / z.dx);
    double sum = 0;
    int n = 0;
    for (int j = 0; j < z.height; ++j) {
      const float x = z.at(i, j);
      if (std::isfinite(x)) {
        sum += x;
        ++n;
      }
    }
    return n ? sum / n : 0.0;
  };
  EXPECT_LT(column_mean(24.0 + 0.005), 0.7 * column_mean(24.6));
}

TEST(ReportPage, FullFixtureIsSelfContainedWithEverySection) {
  const fs::path dir = fresh_dir("full");
  fixture::write_fixture_output(dir, light());
  const ReportStats stats = write_html_report(dir, ReportOptions{});
  const std::string html = slurp(dir / "report.html");
  ASSERT_FALSE(html.empty());
  EXPECT_EQ(stats.bytes, html.size());
  EXPECT_EQ(stats.verdict, "GOOD");
  // Opens offline: no URL of any kind, and no file reference outside the page.
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_EQ(external_reference(html), "");
  EXPECT_NE(html.find("<b>GOOD</b>"), std::string::npos);
  // Table 4 every 25 m, Table 5 with the rejected control marked, chainage notation.
  EXPECT_NE(html.find("<td>K0+030.000</td>"), std::string::npos);
  EXPECT_NE(html.find("<tr class=\"rejected\"><td class=\"l\">T3</td>"), std::string::npos);
  EXPECT_NE(html.find("residual 62 mm &gt; 3 sigma"), std::string::npos);
  EXPECT_NE(html.find("<tr class=\"notfound\"><td class=\"l\">C3</td>"), std::string::npos);
  EXPECT_NE(html.find("From check targets <b>C1</b> at K0+117.000"), std::string::npos);
  EXPECT_NE(html.find("point cloud</td><td>2.70</td><td>3&#8239;100&#8239;000</td>"), std::string::npos);
  EXPECT_EQ(html.find("Incomplete output folder"), std::string::npos);
  if (have_gnuplot()) {
    EXPECT_EQ(stats.figures_missing, 0);
    EXPECT_GE(stats.figures, 9);
    EXPECT_NE(html.find("<svg"), std::string::npos);
    EXPECT_NE(html.find("data:image/png;base64,"), std::string::npos);  // lining image and sections
    EXPECT_EQ(html.find("<?xml"), std::string::npos);
  }
}

TEST(ReportPage, WithoutReferencePlotsAgainstTheTargets) {
  const fs::path dir = fresh_dir("noref");
  auto o = light();
  o.reference = false;
  o.cloud = false;
  fixture::write_fixture_output(dir, o);
  write_html_report(dir);
  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("no reference trajectory"), std::string::npos);
  EXPECT_EQ(html.find("as Table 4"), std::string::npos);
  EXPECT_EQ(html.find("Trajectory against the reference"), std::string::npos);
}

TEST(ReportPage, CheckOutsideToleranceIsNotGood) {
  const fs::path dir = fresh_dir("bad");
  auto o = light();
  o.cloud = false;
  o.check_error_m = 0.035;
  fixture::write_fixture_output(dir, o);
  const ReportStats stats = write_html_report(dir, ReportOptions{});
  EXPECT_EQ(stats.verdict, "NOT GOOD");
  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("check target C1 is off by 35.0 mm horizontally"), std::string::npos);
  ReportOptions loose;
  loose.tolerance_horizontal_m = 0.05;
  EXPECT_EQ(write_html_report(dir, loose).verdict, "GOOD");
}

TEST(ReportPage, MissingFilesAreNamedNotFatal) {
  const fs::path dir = fresh_dir("missing");
  auto o = light();
  o.cloud = false;
  fixture::write_fixture_output(dir, o);
  fs::remove(dir / "diagnostics/roll.csv");
  fs::remove(dir / "diagnostics/error_states.csv");
  fixture::fixture_write(dir / "targets.csv", "id,role\nT1,control\n");  // no status column
  const ReportStats stats = write_html_report(dir, ReportOptions{});
  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("Incomplete output folder"), std::string::npos);
  EXPECT_NE(html.find("diagnostics/roll.csv: missing"), std::string::npos);
  EXPECT_NE(html.find("diagnostics/error_states.csv: missing"), std::string::npos);
  EXPECT_NE(html.find("targets.csv: unreadable"), std::string::npos);
  EXPECT_NE(html.find("No plot: no diagnostics/roll.csv."), std::string::npos);
  EXPECT_EQ(stats.verdict, "NOT PROVEN");
}

TEST(ReportPage, EmptyFolderStillWritesAPage) {
  const fs::path dir = fresh_dir("empty");
  const ReportStats stats = write_html_report(dir, ReportOptions{});
  EXPECT_TRUE(fs::exists(dir / "report.html"));
  EXPECT_EQ(stats.verdict, "NOT PROVEN");
  EXPECT_NE(slurp(dir / "report.html").find("report.json: missing"), std::string::npos);
}

TEST(ReportPage, MalformedJsonIsReported) {
  const fs::path dir = fresh_dir("badjson");
  fixture::fixture_write(dir / "report.json", "{ \"survey\": ");
  write_html_report(dir);
  EXPECT_NE(slurp(dir / "report.html").find("report.json: unreadable"), std::string::npos);
}

TEST(ReportPage, WithoutGnuplotTheTablesRemain) {
  const fs::path dir = fresh_dir("nognuplot");
  auto o = light();
  o.cloud = false;
  fixture::write_fixture_output(dir, o);
  ReportOptions opt;
  opt.gnuplot = "/nonexistent/gnuplot";
  const ReportStats stats = write_html_report(dir, opt);
  EXPECT_EQ(stats.figures, 0);
  EXPECT_GT(stats.figures_missing, 0);
  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("gnuplot is not installed"), std::string::npos);
  EXPECT_NE(html.find("<tr class=\"rejected\">"), std::string::npos);
  EXPECT_EQ(html.find("<svg"), std::string::npos);
}

TEST(ReportOptionsTest, Validates) {
  ReportOptions o;
  std::string why;
  EXPECT_TRUE(o.validate(&why));
  o.tolerance_vertical_m = 0.0;
  EXPECT_FALSE(o.validate(&why));
  EXPECT_NE(why.find("tolerance_vertical_m"), std::string::npos);
  EXPECT_THROW(write_html_report(fresh_dir("opt"), o), std::invalid_argument);
}

// The views gathered while the points stream past (as the point stage does) are the
// views read from the tiles; stored as diagnostics/cloud_views.json they come back
// (to whole intensity units) and the report uses them instead of the tiles, unless
// they do not match cloud/.
TEST(ReportCloud, StreamedViewsEqualTheTilesAndAreStored) {
  const fs::path dir = fresh_dir("stored-views");
  auto o = light();
  o.length_m = 60.0;
  fixture::write_fixture_output(dir, o);
  const OutputFolder f = read_output_folder(dir);
  ASSERT_FALSE(f.tiles.empty());
  const TrackLine track = track_line(f.trajectory);
  const CloudViewRequest req = plan_cloud_views(track, f.targets);
  EXPECT_FALSE(req.section_chainages_m.empty());
  EXPECT_GT(req.zoom_to_m, req.zoom_from_m);
  const CloudViews from_tiles = build_cloud_views(f.tiles, req);
  ASSERT_TRUE(from_tiles.available);

  // The same points in odd-sized chunks, as a stream.
  std::uint64_t total = 0;
  for (const auto& t : f.tiles) total += tmls::LasReader(t).header().point_count;
  CloudViewBuilder builder(req, total, true);
  std::vector<tmls::LasPoint> chunk;
  for (const auto& t : f.tiles) {
    tmls::LasReader reader(t);
    while (reader.read(chunk, 777) > 0) builder.add(chunk);
  }
  CloudViews streamed = builder.finish();
  streamed.tiles_read = f.tiles.size();
  ASSERT_EQ(streamed.points_read, from_tiles.points_read);
  ASSERT_EQ(streamed.overview.value.size(), from_tiles.overview.value.size());
  for (std::size_t k = 0; k < streamed.overview.value.size(); ++k) {
    const float a = streamed.overview.value[k], b = from_tiles.overview.value[k];
    ASSERT_TRUE((std::isnan(a) && std::isnan(b)) || a == b) << "cell " << k;
  }
  ASSERT_EQ(streamed.sections.size(), from_tiles.sections.size());
  ASSERT_EQ(streamed.marks.size(), from_tiles.marks.size());

  const fs::path stored = dir / "diagnostics" / "cloud_views.json";
  write_cloud_views_json(stored, streamed);
  const CloudViews back = read_cloud_views_json(stored);
  EXPECT_TRUE(back.gathered_in_stream);
  EXPECT_EQ(back.points_read, streamed.points_read);
  EXPECT_EQ(back.tiles_read, f.tiles.size());
  ASSERT_EQ(back.overview.width, streamed.overview.width);
  ASSERT_EQ(back.overview.height, streamed.overview.height);
  EXPECT_DOUBLE_EQ(back.overview.x0, streamed.overview.x0);
  for (std::size_t k = 0; k < back.overview.value.size(); ++k) {
    const float a = back.overview.value[k], b = streamed.overview.value[k];
    ASSERT_TRUE((std::isnan(a) && std::isnan(b)) || std::fabs(a - b) <= 0.5f) << "cell " << k;
  }
  ASSERT_EQ(back.sections.size(), streamed.sections.size());
  ASSERT_EQ(back.marks.size(), streamed.marks.size());
  EXPECT_EQ(back.marks[0].id, streamed.marks[0].id);
  EXPECT_DOUBLE_EQ(back.marks[0].angle_deg, streamed.marks[0].angle_deg);

  // The report takes the stored views...
  const ReportStats with_stored = write_html_report(dir, ReportOptions{});
  EXPECT_NE(slurp(dir / "report.html").find("Gathered while the point stage wrote"), std::string::npos);
  EXPECT_EQ(with_stored.cloud_points, streamed.points_read);
  // ...but not views of another cloud: it reads the tiles then.
  CloudViews other = streamed;
  other.points_read += 1;
  write_cloud_views_json(stored, other);
  write_html_report(dir, ReportOptions{});
  const std::string html = slurp(dir / "report.html");
  EXPECT_EQ(html.find("Gathered while the point stage wrote"), std::string::npos);
  EXPECT_NE(html.find("<p class=\"note\">Read "), std::string::npos);
  // A damaged file is named, not fatal.
  tmls::write_file_atomically(stored, "{\"format\": 1, \"overview\": ");
  EXPECT_THROW(read_cloud_views_json(stored), tmls::InputError);
  write_html_report(dir, ReportOptions{});
  EXPECT_EQ(slurp(dir / "report.html").find("Gathered while the point stage wrote"), std::string::npos);
}

// What `tmls process` does ahead of its report (the tables read while the point stage
// runs, the cloud's views handed over in memory) gives the page the folder alone
// gives, to the byte but for its timings.
TEST(ReportPage, WorkDoneAheadGivesThePageOfTheFolder) {
  const fs::path dir = fresh_dir("ahead");
  auto o = light();
  o.length_m = 60.0;
  fixture::write_fixture_output(dir, o);
  const OutputFolder f = read_output_folder(dir);
  ASSERT_FALSE(f.tiles.empty());
  const TrackLine track = track_line(f.trajectory);
  CloudViews views = build_cloud_views(f.tiles, plan_cloud_views(track, f.targets));
  views.tiles_read = f.tiles.size();
  ASSERT_TRUE(views.available);
  write_cloud_views_json(dir / "diagnostics" / "cloud_views.json", views);

  // The page's own timings are the only thing that may differ.
  const std::regex timings("(<td class=\"l\">this report</td><td>|<td class=\"l\">total</td><td>|generated in )[0-9.]+");
  auto without_timings = [&](const std::string& html) { return std::regex_replace(html, timings, "$1T"); };
  const ReportStats alone = write_html_report(dir, ReportOptions{});
  const std::string page_alone = without_timings(slurp(dir / "report.html"));
  ReportStats with_ahead;
  {
    ReportAhead ahead(dir, ReportOptions{});
    ahead.set_cloud_views(as_stored(views));
    std::filesystem::remove(dir / "diagnostics" / "cloud_views.json");  // not read again
    with_ahead = write_html_report(dir, ReportOptions{}, tmls::null_feedback(), &ahead);
  }
  const std::string page_ahead = without_timings(slurp(dir / "report.html"));

  // As `tmls process` reads them: all tables but deviations.csv while it is still to be
  // written, deviations.csv once it is (the order: ReportFolder.DeviationsReadAfterTheirCall).
  const fs::path deviations = dir / "diagnostics" / "deviations.csv";
  const fs::path later = dir / "deviations.later";
  ASSERT_TRUE(fs::exists(deviations));
  {
    ReportAhead ahead(ReportOptions{});
    fs::rename(deviations, later);
    ahead.read_tables(dir, true);
    fs::rename(later, deviations);
    ahead.deviations_written();
    ahead.set_cloud_views(as_stored(views));
    write_html_report(dir, ReportOptions{}, tmls::null_feedback(), &ahead);
  }
  EXPECT_TRUE(without_timings(slurp(dir / "report.html")) == page_alone) << "the page differs when deviations.csv comes later";

  EXPECT_EQ(with_ahead.figures, alone.figures);
  EXPECT_EQ(with_ahead.figures_missing, alone.figures_missing);
  EXPECT_NE(page_ahead.find("Gathered while the point stage wrote"), std::string::npos);
  ASSERT_EQ(page_ahead.size(), page_alone.size());
  EXPECT_TRUE(page_ahead == page_alone) << "the pages differ from byte "
                                        << std::mismatch(page_ahead.begin(), page_ahead.end(), page_alone.begin()).first - page_ahead.begin();
}

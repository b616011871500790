// report.html in a real browser: headless Debian chromium loads the page
// with no console or resource error, and a screenshot of it is not blank. Suite
// names contain "Browser": the sanitizer run skips them (make test-asan).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "fixture.hpp"
#include "tmls/report/child_process.hpp"
#include "tmls/report/html_report.hpp"

namespace fs = std::filesystem;
using namespace tmls::report;

namespace {

using fixture::slurp;

struct BrowserRun {
  bool ran = false;
  std::string dom, log;
};

// chromium --headless on file://page; with `screenshot`, a 1280 x height capture.
BrowserRun run_chromium(const fs::path& page, const fs::path& work, const fs::path& screenshot = {}, int height = 4000) {
  BrowserRun run;
  const fs::path profile = work / "chromium-profile";
  fs::remove_all(profile);
  fs::create_directories(profile);
  std::vector<std::string> argv = {"chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                                   "--disable-background-networking", "--disable-component-update", "--disable-sync",
                                   "--hide-scrollbars", "--user-data-dir=" + profile.string(), "--enable-logging=stderr", "--v=0"};
  if (screenshot.empty()) {
    argv.push_back("--dump-dom");
  } else {
    argv.push_back("--screenshot=" + screenshot.string());
    argv.push_back("--window-size=1280," + std::to_string(height));
  }
  argv.push_back("file://" + fs::absolute(page).string());
  const fs::path out = work / "chromium.out", err = work / "chromium.err";
  const ChildResult r = run_child(argv, {}, out, err, 120.0);
  run.ran = r.started && !r.timed_out && r.exit_code == 0;
  run.dom = slurp(out);
  run.log = slurp(err);
  return run;
}

// Lines chromium logs for the page's console (INFO:CONSOLE, ERROR:CONSOLE ...).
std::vector<std::string> console_lines(const std::string& log) {
  std::vector<std::string> lines;
  std::istringstream in(log);
  std::string line;
  while (std::getline(in, line)) {
    if (line.find(":CONSOLE") != std::string::npos) lines.push_back(line);
  }
  return lines;
}

bool have_browser() { return !find_program("chromium").empty(); }

fs::path work_dir(const std::string& name) {
  const fs::path dir = fs::path(TMLS_BINARY_DIR) / "test-report" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

}  // namespace

// The hook in the page and the log scan catch errors: a broken page is caught.
TEST(ReportBrowser, CatchesABrokenPage) {
  if (!have_browser()) GTEST_SKIP() << "chromium not installed";
  const fs::path dir = work_dir("browser-broken");
  const fs::path good = dir / "good" / "report.html";
  write_html_report(dir / "good");  // an empty folder: a page that says what is missing
  std::string html = slurp(good);
  const std::size_t body = html.find("</main>");
  ASSERT_NE(body, std::string::npos);
  html.insert(body, "<img src=\"missing.png\"><script>console.error('boom'); notDefined();</script>");
  std::ofstream(dir / "broken.html") << html;
  const BrowserRun run = run_chromium(dir / "broken.html", dir);
  ASSERT_TRUE(run.ran) << run.log;
  EXPECT_NE(run.dom.find("data-errors=\""), std::string::npos);
  EXPECT_NE(run.dom.find("notDefined"), std::string::npos);
  EXPECT_NE(run.dom.find("missing.png"), std::string::npos);
  EXPECT_GE(console_lines(run.log).size(), 2u);
}

TEST(ReportBrowser, LoadsWithoutErrorsAndIsNotBlank) {
  if (!have_browser()) GTEST_SKIP() << "chromium not installed";
  const fs::path dir = work_dir("browser");
  fixture::FixtureOptions o;
  o.profile_spacing_m = 0.2;
  o.points_per_profile = 240;
  fixture::write_fixture_output(dir / "out", o);
  write_html_report(dir / "out");
  const fs::path page = dir / "out" / "report.html";

  const BrowserRun dom = run_chromium(page, dir);
  ASSERT_TRUE(dom.ran) << dom.log;
  EXPECT_NE(dom.dom.find("data-loaded=\"1\""), std::string::npos) << "the load event did not fire";
  EXPECT_EQ(dom.dom.find("data-errors=\""), std::string::npos) << dom.dom.substr(0, 400);
  const auto console = console_lines(dom.log);
  EXPECT_TRUE(console.empty()) << console.front();
  EXPECT_NE(dom.dom.find("Survey report: fixture-260m"), std::string::npos);

  const fs::path png = dir / "screenshot.png";
  const BrowserRun shot = run_chromium(page, dir, png, 4000);
  ASSERT_TRUE(shot.ran) << shot.log;
  ASSERT_TRUE(fs::exists(png));
  if (find_program("node").empty()) GTEST_SKIP() << "node not installed: screenshot not decoded";
  const fs::path stats = dir / "png_stats.txt";
  const ChildResult r = run_child({"node", std::string(TMLS_SOURCE_DIR) + "/tests/report/png_stats.js", png.string()}, {}, stats,
                                  dir / "png_stats.err", 60.0);
  ASSERT_TRUE(r.started && r.exit_code == 0) << slurp(dir / "png_stats.err");
  std::istringstream in(slurp(stats));
  int width = 0, height = 0, colours = 0;
  double non_white = 0;
  in >> width >> height >> colours >> non_white;
  EXPECT_EQ(width, 1280);
  EXPECT_EQ(height, 4000);
  // A blank or unstyled page has a handful of colours; plots, the verdict banner
  // and the lining image give thousands, and cover a good part of the page.
  EXPECT_GT(colours, 500);
  EXPECT_GT(non_white, 0.10);
}

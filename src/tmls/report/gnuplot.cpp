#include "tmls/report/gnuplot.hpp"

#include <fmt/format.h>
#include <stdlib.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <future>
#include <optional>
#include <memory>
#include <mutex>
#include <numeric>
#include <sstream>

#include "tmls/report/child_process.hpp"
#include "tmls/report/png_image.hpp"

namespace tmls::report {
namespace fs = std::filesystem;
namespace {

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A private temporary folder, removed with its content on destruction.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "tmls-report-XXXXXX").string();
    if (::mkdtemp(tmpl.data())) path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty()) fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

void replace_all(std::string& s, std::string_view from, std::string_view to) {
  std::size_t pos = 0;
  while ((pos = s.find(from, pos)) != std::string::npos) {
    s.replace(pos, from.size(), to);
    pos += to.size();
  }
}

}  // namespace

// A gnuplot process started ahead (Gnuplot::start_ahead, and the first with the
// check), with the folder its batch will use and its stderr file in it.
struct Gnuplot::Process {
  TempDir dir;
  std::unique_ptr<PendingChild> child;
};

struct Gnuplot::Ahead {
  std::mutex mutex;
  std::vector<std::unique_ptr<Process>> ready;
};

std::string gnuplot_quote(std::string_view text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'') {
      out += "''";
    } else if (static_cast<unsigned char>(c) >= 0x20) {
      out += c;
    }
  }
  out += "'";
  return out;
}

std::string gnuplot_datablock(std::string_view name, const std::vector<std::vector<double>>& columns) {
  std::string out = fmt::format("${} << EOD\n", name);
  const std::size_t rows = columns.empty() ? 0 : columns.front().size();
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const double v = r < columns[c].size() ? columns[c][r] : std::nan("");
      if (c) out += ' ';
      if (std::isfinite(v)) {
        out += fmt::format("{:.10g}", v);
      } else {
        out += "NaN";
      }
    }
    out += '\n';
  }
  out += "EOD\n";
  return out;
}

std::string clean_svg_for_html(std::string svg, const std::string& id_prefix) {
  const std::size_t start = svg.find("<svg");
  if (start == std::string::npos) return {};
  svg.erase(0, start);
  // Namespace declarations are not needed inside HTML and are the only URLs gnuplot writes.
  replace_all(svg, " xmlns=\"http://www.w3.org/2000/svg\"", "");
  replace_all(svg, " xmlns:xlink=\"http://www.w3.org/1999/xlink\"", "");
  replace_all(svg, "\n xmlns=\"http://www.w3.org/2000/svg\"", "");
  replace_all(svg, "\n xmlns:xlink=\"http://www.w3.org/1999/xlink\"", "");
  for (const char q : {'\'', '"'}) {
    const std::string quote(1, q);
    replace_all(svg, "id=" + quote, "id=" + quote + id_prefix);
    replace_all(svg, "href=" + quote + "#", "href=" + quote + "#" + id_prefix);
  }
  replace_all(svg, "url(#", "url(#" + id_prefix);
  // Empty groups draw nothing; gnuplot's SVG terminal opens one whose stroke it
  // carries over from the plot before in the same process: gone, a plot's SVG does
  // not depend on which plots ran before it.
  std::string out;
  out.reserve(svg.size());
  std::size_t from = 0;
  for (std::size_t at = svg.find("<g "); at != std::string::npos; at = svg.find("<g ", at + 1)) {
    const std::size_t open_end = svg.find('>', at);
    if (open_end == std::string::npos) break;
    std::size_t k = open_end + 1;
    while (k < svg.size() && (svg[k] == '\n' || svg[k] == ' ' || svg[k] == '\t')) ++k;
    if (svg.compare(k, 4, "</g>") != 0) continue;
    k += 4;
    if (k < svg.size() && svg[k] == '\n') ++k;
    out.append(svg, from, at - from);
    from = k;
    at = k - 1;
  }
  if (from == 0) return svg;
  out.append(svg, from, std::string::npos);
  return out;
}

std::string substitute_svg_images(const std::string& svg, const std::vector<std::string>& pngs, std::string* error) {
  static constexpr std::string_view kDataUrl = "data:image/png;base64,";
  std::size_t drawn = 0;
  for (std::size_t at = svg.find(kDataUrl); at != std::string::npos; at = svg.find(kDataUrl, at + 1)) ++drawn;
  if (drawn != pngs.size()) {
    if (error) *error = fmt::format("gnuplot drew {} image(s) where {} were expected", drawn, pngs.size());
    return {};
  }
  std::string out;
  out.reserve(svg.size());
  std::size_t from = 0;
  for (const std::string& png : pngs) {
    const std::size_t at = svg.find(kDataUrl, from) + kDataUrl.size();
    // The URL ends at its closing quote (base64 holds none).
    std::size_t end = svg.find_first_of("'\"", at);
    if (end == std::string::npos) end = svg.size();
    out.append(svg, from, at - from);
    out += base64_encode(png);
    from = end;
  }
  out.append(svg, from, std::string::npos);
  return out;
}

// Started now, waiting on its standard input (Ahead); with `ask_version`, it is asked
// first for its version, which it prints on descriptor 3, the line `gnuplot --version`
// prints (gnuplot's version string is a number with one decimal, GPVAL_VERSION).
std::unique_ptr<Gnuplot::Process> Gnuplot::start_process(bool ask_version) const {
  auto process = std::make_unique<Process>();
  if (process->dir.path().empty()) return nullptr;
  process->child = std::make_unique<PendingChild>(std::vector<std::string>{program_}, fs::path(),
                                                  process->dir.path() / "stderr.txt", ask_version);
  if (!process->child->started()) return nullptr;
  if (ask_version) {
    process->child->send(
        "set print '/dev/fd/3'\n"
        "print sprintf('gnuplot %.1f patchlevel %s', GPVAL_VERSION, GPVAL_PATCHLEVEL)\n"
        "unset print\n");
  }
  return process;
}

Gnuplot::Probe Gnuplot::probe(PendingChild* first, double timeout_s) {
  Probe p;
  if (!first || !first->read_reply(p.version, timeout_s)) {
    p.version.clear();
    return p;
  }
  while (!p.version.empty() && (p.version.back() == '\n' || p.version.back() == '\r')) p.version.pop_back();
  p.available = true;
  return p;
}

Gnuplot::Gnuplot(std::string program, double timeout_s)
    : program_(std::move(program)), timeout_s_(timeout_s), ahead_(std::make_shared<Ahead>()) {
  // The check that gnuplot runs is the first process of the next batch (no process
  // of its own): it starts now and is asked for its version; available() waits for
  // the answer, so a report builds its figures meanwhile.
  PendingChild* first = nullptr;
  if (!find_program(program_).empty()) {
    if (auto process = start_process(true)) {
      first = process->child.get();
      ahead_->ready.push_back(std::move(process));
    }
  }
  // Taken by a batch only once available() has the answer: the pointer outlives it.
  probe_ = std::async(std::launch::deferred, &Gnuplot::probe, first, std::max(timeout_s_, 10.0)).share();
}

void Gnuplot::start_ahead() const {
  std::lock_guard lock(ahead_->mutex);
  while (ahead_->ready.size() < 2) {
    auto process = start_process(false);
    if (!process) return;
    ahead_->ready.push_back(std::move(process));
  }
}

std::string Gnuplot::svg(const std::string& body, int width, int height, const std::string& id_prefix, std::string* error,
                         const std::vector<std::pair<std::string, std::string>>& files) const {
  auto fail = [&](std::string why) {
    if (error) *error = std::move(why);
    return std::string();
  };
  if (!available()) return fail("gnuplot is not installed");
  TempDir dir;
  if (dir.path().empty()) return fail("no temporary folder");
  const auto script = dir.path() / "plot.gp";
  const auto out = dir.path() / "plot.svg";
  const auto err = dir.path() / "stderr.txt";
  for (const auto& [name, bytes] : files) {
    // Names are ours (figures.cpp), plain file names; anything else is refused.
    if (name.empty() || name.find('/') != std::string::npos || name[0] == '.') return fail("bad data file name");
    std::ofstream f(dir.path() / name, std::ios::binary);
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!f) return fail("cannot write a gnuplot data file");
  }
  {
    std::ofstream s(script, std::ios::binary);
    s << fmt::format("set terminal svg size {},{} noenhanced font 'sans,12' background '#ffffff'\n", width, height);
    s << "set encoding utf8\ncd " << gnuplot_quote(dir.path().string()) << "\nset output " << gnuplot_quote(out.string()) << "\n";
    s << body << "\nunset output\n";
    if (!s) return fail("cannot write the gnuplot script");
  }
  const ChildResult r = run_child({program_, script.string()}, {}, {}, err, timeout_s_);
  if (!r.started) return fail("gnuplot could not be started");
  if (r.timed_out) return fail(fmt::format("gnuplot took more than {:.0f} s", timeout_s_));
  if (r.exit_code != 0) {
    std::string msg = read_all(err);
    if (msg.size() > 400) msg.resize(400);
    return fail("gnuplot failed: " + msg);
  }
  std::string result = clean_svg_for_html(read_all(out), id_prefix);
  if (result.empty()) return fail("gnuplot wrote no SVG");
  return result;
}

void Gnuplot::run_group(const std::vector<Job>& jobs, const std::vector<std::size_t>& which,
                        std::vector<Result>& results) const {
  // A process started ahead, with its folder, when there is one; else both now.
  std::unique_ptr<Process> started;
  {
    std::lock_guard lock(ahead_->mutex);
    if (!ahead_->ready.empty()) {
      started = std::move(ahead_->ready.back());
      ahead_->ready.pop_back();
    }
  }
  std::optional<TempDir> own_dir;
  if (!started) own_dir.emplace();
  const TempDir& dir = started ? started->dir : *own_dir;
  bool ok = !dir.path().empty();
  std::string script = "set encoding utf8\n";
  for (std::size_t n = 0; ok && n < which.size(); ++n) {
    const Job& job = jobs[which[n]];
    const fs::path sub = dir.path() / fmt::format("p{}", n);
    std::error_code ec;
    fs::create_directory(sub, ec);
    ok = !ec;
    for (const auto& [name, bytes] : job.files) {
      if (!ok) break;
      if (name.empty() || name.find('/') != std::string::npos || name[0] == '.') {
        ok = false;  // refused as in svg(); the single run below says so
        break;
      }
      std::ofstream f(sub / name, std::ios::binary);
      f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
      ok = static_cast<bool>(f);
    }
    // Each plot from a clean state, as in its own process; "done" marks it finished.
    script += fmt::format("reset session\nset terminal svg size {},{} noenhanced font 'sans,12' background '#ffffff'\n",
                          job.width, job.height);
    script += "cd " + gnuplot_quote(sub.string()) + "\nset output " + gnuplot_quote((sub / "plot.svg").string()) + "\n";
    script += job.body + "\nunset output\n";
    script += "set print " + gnuplot_quote((sub / "done").string()) + "\nprint 'done'\nunset print\n";
  }
  if (ok) {
    const fs::path script_path = dir.path() / "plots.gp";
    std::ofstream s(script_path, std::ios::binary);
    s << script;
    ok = static_cast<bool>(s);
    s.close();
    if (ok) {
      // The started process reads `load 'plots.gp'` on its standard input: the same
      // script as the file argument of a new one.
      const double timeout_s = timeout_s_ * static_cast<double>(which.size());
      const ChildResult r =
          started ? started->child->finish("load " + gnuplot_quote(script_path.string()) + "\n", timeout_s)
                  : run_child({program_, script_path.string()}, {}, {}, dir.path() / "stderr.txt", timeout_s);
      ok = r.started && !r.timed_out;
    }
  }
  for (std::size_t n = 0; n < which.size(); ++n) {
    const Job& job = jobs[which[n]];
    const fs::path sub = dir.path() / fmt::format("p{}", n);
    std::error_code ec;
    Result& out = results[which[n]];
    if (ok && fs::exists(sub / "done", ec)) out.svg = clean_svg_for_html(read_all(sub / "plot.svg"), job.id_prefix);
    if (out.svg.empty()) out.svg = svg(job.body, job.width, job.height, job.id_prefix, &out.error, job.files);
  }
}

std::vector<Gnuplot::Result> Gnuplot::svg_batch(const std::vector<Job>& jobs) const {
  std::vector<Result> results(jobs.size());
  if (!available()) {
    for (Result& r : results) r.error = "gnuplot is not installed";
    return results;
  }
  if (jobs.size() < 4) {
    std::vector<std::size_t> all(jobs.size());
    for (std::size_t k = 0; k < all.size(); ++k) all[k] = k;
    run_group(jobs, all, results);
    return results;
  }
  // Two groups of about the same work, the script's and its files' bytes standing
  // for a plot's time (the data it reads and draws): the largest plots first, each
  // to the lighter group (a plot's SVG does not depend on its group).
  std::vector<std::size_t> order(jobs.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  auto weight = [&](std::size_t k) {
    std::size_t w = jobs[k].body.size();
    for (const auto& file : jobs[k].files) w += file.second.size();
    return w;
  };
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return weight(a) > weight(b); });
  std::vector<std::size_t> group[2];
  std::size_t load[2] = {0, 0};
  for (std::size_t k : order) {
    const int g = load[1] < load[0] ? 1 : 0;
    group[g].push_back(k);
    load[g] += weight(k);
  }
  for (auto& g : group) std::sort(g.begin(), g.end());
  auto second = std::async(std::launch::async, [&] { run_group(jobs, group[1], results); });
  run_group(jobs, group[0], results);
  second.get();
  return results;
}

}  // namespace tmls::report

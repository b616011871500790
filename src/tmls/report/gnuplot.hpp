#pragma once
// Plots by gnuplot (Debian gnuplot-nox), terminal svg, run as a child process on a
// script file: the data travel inside the script as datablocks, titles as quoted
// strings (gnuplot_quote), so nothing from the output folder reaches a shell.
#include <future>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace tmls::report {

// A gnuplot single-quoted string: quotes doubled, control characters dropped.
// Use with `noenhanced` text (the runner sets it) so ^ _ { } @ & stay literal.
std::string gnuplot_quote(std::string_view text);

// "$name << EOD" ... "EOD" from rows of numbers (NaN written as NaN: a gap).
std::string gnuplot_datablock(std::string_view name, const std::vector<std::vector<double>>& columns);

class PendingChild;

class Gnuplot {
 public:
  // `program`: "gnuplot" looked up in PATH, or a path (tests point it elsewhere).
  // The check that it runs starts here, in the background: the first gnuplot process
  // the next svg_batch will use starts and is asked for its version (the line
  // `gnuplot --version` prints); available() and version() wait for its answer, so a
  // report builds its figures meanwhile.
  explicit Gnuplot(std::string program = "gnuplot", double timeout_s = 60.0);
  bool available() const { return probe_.get().available; }
  const std::string& version() const { return probe_.get().version; }

  // Runs `body` after the terminal setup (svg of width x height pixels) and returns
  // the SVG, ready to inline in HTML: no XML prolog, no namespace URLs, every id
  // prefixed with `id_prefix` so that several plots live in one page. Empty on
  // failure, with the reason in *error.
  // `files` (name, bytes) are written beside the script first, and the script runs
  // in their folder, so `plot 'name' binary ...` reads them (large images).
  std::string svg(const std::string& body, int width, int height, const std::string& id_prefix, std::string* error,
                  const std::vector<std::pair<std::string, std::string>>& files = {}) const;

  // Starts, now, the second of the two gnuplot processes the next svg_batch will use
  // (the first started with the check): each loads
  // its libraries and waits for its script on its standard input, so that the batch
  // does not wait for their start (a process start costs more than most plots). A
  // program that does not run is found out as before, at the batch.
  void start_ahead() const;

  // Several plots in one gnuplot process each for up to two groups run side by side
  // (a process start costs more than most plots): the same SVG as svg() for each job,
  // in order. A plot the batch did not finish (a script error stops gnuplot) is run
  // again on its own, so its error message is its own.
  struct Job {
    std::string body;
    int width = 0, height = 0;
    std::string id_prefix;
    std::vector<std::pair<std::string, std::string>> files;
  };
  struct Result {
    std::string svg;    // empty on failure
    std::string error;
  };
  std::vector<Result> svg_batch(const std::vector<Job>& jobs) const;

 private:
  void run_group(const std::vector<Job>& jobs, const std::vector<std::size_t>& which,
                 std::vector<Result>& results) const;
  struct Probe {
    bool available = false;
    std::string version;
  };
  struct Process;
  struct Ahead;
  static Probe probe(PendingChild* first, double timeout_s);
  std::unique_ptr<Process> start_process(bool ask_version) const;
  std::string program_;
  double timeout_s_;
  std::shared_future<Probe> probe_;
  std::shared_ptr<Ahead> ahead_;  // shared by copies; the processes end with the last
};

// The inlining step of Gnuplot::svg, exposed for tests.
std::string clean_svg_for_html(std::string svg, const std::string& id_prefix);

// The pictures of the images in a gnuplot SVG (each an <image> of a PNG data URL)
// replaced, in order, by `pngs` (PNG files), the places and sizes kept. Empty, with
// the reason in *error, when the SVG does not hold exactly as many images.
std::string substitute_svg_images(const std::string& svg, const std::vector<std::string>& pngs, std::string* error);

}  // namespace tmls::report

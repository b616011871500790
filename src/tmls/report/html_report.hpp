#pragma once
// report.html: built from what `tmls process` wrote into the output
// folder (docs/architecture.md, "Output folder"), so it depends on io only.
// One self-contained page (no external URL; plots by gnuplot inlined as SVG), read
// as described in docs/report.md.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "tmls/core/feedback.hpp"

namespace tmls::report {

struct ReportOptions {
  // The verdict: GOOD when every check target found is within these (and the
  // trajectory within them against a reference, when there is one).
  double tolerance_horizontal_m = 0.020;
  double tolerance_vertical_m = 0.020;
  std::string gnuplot = "gnuplot";   // program name or path; missing = page without plots
  bool read_cloud = true;            // false: no cross-sections or lining image
  // The folder named on the page when the report is written into a staging folder
  // that is renamed afterwards (io/staged_folder.hpp); empty = the folder read.
  std::filesystem::path shown_out_dir;
  bool validate(std::string* error) const;
};

struct ReportStats {
  std::filesystem::path html;
  std::uintmax_t bytes = 0;
  double seconds = 0.0;              // whole report
  double cloud_seconds = 0.0;        // reading the LAS tiles
  std::uint64_t cloud_points = 0;
  int figures = 0;                   // plots drawn
  int figures_missing = 0;           // plots left out (no data or no gnuplot)
  std::string verdict;               // "GOOD", "NOT GOOD" or "NOT PROVEN"
};

struct CloudViews;
struct CsvTable;
struct TrackLine;
class ReportAhead;

// The track centre of trajectory.csv as the cloud views plan it (cloud_views.hpp);
// empty where a column is missing.
TrackLine track_line(const CsvTable& trajectory);

// Reads OUT/report.json, OUT/trajectory.csv, OUT/targets.csv, OUT/diagnostics/*.csv
// and OUT/cloud/*.las, writes OUT/report.html atomically.
void write_html_report(const std::filesystem::path& out_dir, Feedback& feedback = null_feedback());

// The same with options; what was written. `ahead`: the work done for this report
// while the point stage ran (below); the page is the same without it.
ReportStats write_html_report(const std::filesystem::path& out_dir, const ReportOptions& options,
                              Feedback& feedback = null_feedback(), ReportAhead* ahead = nullptr);

// What `tmls process` does for its report ahead of it, while the point stage runs
// (docs/report.md#plots): once trajectory.csv, targets.csv and the diagnostics are
// written, their tables are read in the background and gnuplot's check runs; the
// views of the cloud are handed over as the point stage gathered them, instead of
// being read back from diagnostics/cloud_views.json. The page is the one the folder
// alone gives.
class ReportAhead {
 public:
  // Starts at once, in the background; `options` as given to write_html_report.
  ReportAhead(std::filesystem::path out_dir, const ReportOptions& options);
  // Only gnuplot, at once: its check and the processes the plots will use
  // (Gnuplot::start_ahead), so that their start overlaps earlier work; the tables
  // are read from read_tables().
  explicit ReportAhead(const ReportOptions& options);
  // Starts reading the tables of `out_dir` in the background, once they are written;
  // with `deviations_to_come`, once all but diagnostics/deviations.csv are, which is
  // read after deviations_written() (or the report) says it is there or will not be.
  void read_tables(std::filesystem::path out_dir, bool deviations_to_come = false);
  void deviations_written();
  ~ReportAhead();  // waits for the background work
  ReportAhead(const ReportAhead&) = delete;
  ReportAhead& operator=(const ReportAhead&) = delete;
  // The views the point stage gathered, in the form diagnostics/cloud_views.json
  // holds them (cloud_views.hpp, as_stored).
  void set_cloud_views(CloudViews views);

  struct State;

 private:
  friend ReportStats write_html_report(const std::filesystem::path&, const ReportOptions&, Feedback&, ReportAhead*);
  std::unique_ptr<State> state_;
};

}  // namespace tmls::report

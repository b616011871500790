#pragma once
// `tmls process SURVEY --out DIR` (SPEC 3, docs/architecture.md): the stages in
// order, each timed, and everything the output folder holds.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tmls/core/feedback.hpp"
#include "tmls/nav/solver.hpp"

namespace tmls::pipeline {

// Tile length bounds: the tile count sizes the work (one LAS file per tile).
inline constexpr double kMinTileLength_m = 1.0;
inline constexpr double kMaxTileLength_m = 100000.0;

struct ProcessOptions {
  std::filesystem::path survey;        // folder or survey.toml
  std::filesystem::path out_dir;
  nav::SolverOptions solver;
  double tile_length_m = 50.0;
  bool unrolled = false;               // also write the unrolled cloud
  bool laz = false;                    // tiles as LAZ (.laz) instead of LAS (.las)
  bool write_cloud = true;             // false: trajectory and targets only
  bool write_html = true;
  std::uint16_t survey_number = 1;     // LAS point source id
  // With fewer than 2 usable control targets the run is refused (InputError naming
  // each target and why), unless this is set: then the output is dead-reckoned from
  // the first pose and says so.
  bool unreferenced = false;
  // Target extraction reads the whole scan rather than the spans near the targets
  // (docs/pointcloud.md "Reading only near the targets"); the same targets either way.
  bool extract_from_whole_scan = false;
  bool validate(std::string* error) const;
};

struct StageTiming {
  std::string name;
  double seconds = 0.0;
  double items_per_s = 0.0;            // 0 when the stage has no natural item
  // Processor time of the process (every thread, and the report's gnuplot runs) over
  // the stage: cpu_seconds / seconds is the number of cores kept busy.
  double cpu_seconds = 0.0;
};

struct ProcessSummary {
  std::filesystem::path out_dir;
  std::filesystem::path report_html;   // empty when not written
  double length_m = 0.0;
  double duration_s = 0.0;
  std::uint64_t points_in = 0;
  std::uint64_t points_out = 0;
  std::vector<std::string> controls_used;
  std::vector<nav::RejectedControl> controls_rejected;
  int checks_found = 0;
  int checks_total = 0;
  double check_horizontal_mean_m = -1.0;   // < 0: not known
  double check_vertical_mean_m = -1.0;
  bool has_reference = false;
  double lateral_mean_abs_m = 0.0, lateral_max_abs_m = 0.0;
  double vertical_mean_abs_m = 0.0, vertical_max_abs_m = 0.0;
  std::vector<StageTiming> stages;
  std::vector<std::string> warnings;
};

// Throws InputError on bad input; writes nothing under a final name that is not complete.
ProcessSummary run_process(const ProcessOptions& options, Feedback& feedback = null_feedback());

}  // namespace tmls::pipeline

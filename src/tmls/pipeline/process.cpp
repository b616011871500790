#include "tmls/pipeline/process.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <future>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <sys/resource.h>
#include <tbb/parallel_invoke.h>

#include "tmls/core/angles.hpp"
#include "tmls/core/chainage.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/atomic_file.hpp"
#include "tmls/io/scan_time_span.hpp"
#include "tmls/io/staged_folder.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/io/trajectory_csv.hpp"
#include "tmls/io/trajectory_sbet.hpp"
#include "tmls/nav/dead_reckoning.hpp"
#include "tmls/nav/evaluation.hpp"
#include "tmls/pipeline/diagnostics.hpp"
#include "tmls/pipeline/target_table.hpp"
#include "tmls/pipeline/report_json.hpp"
#include "tmls/report/cloud_views.hpp"
#include "tmls/report/html_report.hpp"
#include "tmls/report/output_folder.hpp"
#include "tmls/scan/cloud.hpp"
#include "tmls/scan/targets.hpp"

namespace tmls::pipeline {

bool ProcessOptions::validate(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (survey.empty()) return fail("no survey given");
  if (out_dir.empty()) return fail("no output folder given (--out)");
  // Bounded: the tile count sizes the work (one open file per tile).
  if (!(tile_length_m >= kMinTileLength_m && tile_length_m <= kMaxTileLength_m)) {
    return fail(fmt::format("tile length {} m is out of range [{}, {}] m", tile_length_m, kMinTileLength_m,
                            kMaxTileLength_m));
  }
  std::string solver_error;
  if (!solver.validate(&solver_error)) return fail(solver_error);
  return true;
}

namespace {

using Clock = std::chrono::steady_clock;

// Processor seconds used so far by this process's threads and its finished children.
double cpu_seconds_used() {
  double total = 0.0;
  for (int who : {RUSAGE_SELF, RUSAGE_CHILDREN}) {
    rusage u{};
    if (getrusage(who, &u) != 0) continue;
    total += static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
             1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  }
  return total;
}

class StageClock {
 public:
  explicit StageClock(std::vector<StageTiming>& stages, std::string name)
      : stages_(stages), name_(std::move(name)), start_(Clock::now()), cpu_start_(cpu_seconds_used()) {}
  void done(double items = 0.0) {
    const double s = std::chrono::duration<double>(Clock::now() - start_).count();
    stages_.push_back({name_, s, items > 0.0 && s > 0.0 ? items / s : 0.0, cpu_seconds_used() - cpu_start_});
  }

 private:
  std::vector<StageTiming>& stages_;
  std::string name_;
  Clock::time_point start_;
  double cpu_start_;
};

// Warnings go to the user and into report.json.
class CollectingFeedback : public Feedback {
 public:
  CollectingFeedback(Feedback& inner, std::vector<std::string>& warnings)
      : inner_(inner), warnings_(warnings) {}
  void warn(const std::string& m) override {
    warnings_.push_back(m);
    inner_.warn(m);
  }
  void info(const std::string& m) override { inner_.info(m); }
  void progress_begin(const std::string& s, std::uint64_t t) override { inner_.progress_begin(s, t); }
  void progress_update(std::uint64_t d) override { inner_.progress_update(d); }
  void progress_end() override { inner_.progress_end(); }

 private:
  Feedback& inner_;
  std::vector<std::string>& warnings_;
};

// Why fewer than 2 control targets could be used, target by target.
std::string unusable_controls_message(const std::vector<Target>& targets,
                                      const std::vector<TargetObservation>& observations,
                                      const nav::SolverResult& result) {
  std::string out = fmt::format("{} usable control target(s), at least 2 are needed to georeference (give "
                                "--unreferenced for a cloud that is not tied to the grid):",
                                result.used_controls.size());
  std::map<std::string, std::string> rejected;
  for (const auto& r : result.rejected_controls) rejected.emplace(r.id, r.reason);
  std::map<std::string, int> observed;
  for (const auto& o : observations) ++observed[o.id];
  std::size_t controls = 0;
  for (const Target& t : targets) {
    if (t.role != TargetRole::Control) continue;
    ++controls;
    std::string why = "used";
    if (const auto it = rejected.find(t.id); it != rejected.end()) {
      why = "rejected: " + it->second;
    } else if (!observed.contains(t.id)) {
      why = "not found in the scan (no observation)";
    }
    out += fmt::format(" {} {};", t.id, why);
  }
  if (controls == 0) out += " the targets file lists no target with role 'control';";
  out.back() = '.';
  return out;
}

// Points whose time lies outside the trajectory are dropped and counted; a scan mostly
// outside it is an error (a wrong scanner_time_offset_s or time base).
void check_points_inside_trajectory(const SurveyConfig& config, const scan::CloudResult& cloud) {
  const auto it = cloud.filtered.find("outside_trajectory");
  if (it == cloud.filtered.end() || cloud.points_in == 0) return;
  if (2 * it->second > cloud.points_in) {
    throw InputError(config.files.scan.front().string(), 0, "",
                     fmt::format("{} of {} scan points lie outside the trajectory's time span (check "
                                 "calibration.scanner_time_offset_s and the time base)",
                                 it->second, cloud.points_in));
  }
}

// The report's views of the cloud (report/cloud_views.hpp), gathered while the point
// stage streams the points past, from the trajectory and targets.csv just written.
class ViewObserver : public scan::PointObserver {
 public:
  ViewObserver(report::CloudViewRequest request, std::uint64_t total_points)
      : builder_(std::move(request), total_points, true) {}
  void observe(std::span<const LasPoint> points) override { builder_.add(points); }
  report::CloudViews finish() { return builder_.finish(); }

 private:
  report::CloudViewBuilder builder_;
};

// At most ~20000 epochs of the trajectory, as the report reads trajectory.csv: every
// stride-th and the last, from one pass.
report::TrackLine track_line(TrajectorySource& t) {
  report::TrackLine line;
  const std::size_t n = t.size();
  if (!t.layout().chainage || n == 0) return line;
  const std::size_t stride = std::max<std::size_t>(1, n / 20000);
  auto add = [&](const TrajectoryEpoch& e) {
    line.time_s.push_back(e.time_s);
    line.chainage_m.push_back(e.chainage_m);
    line.east_m.push_back(e.position_nav.x());
    line.north_m.push_back(e.position_nav.y());
    line.height_m.push_back(e.position_nav.z());
    line.heading_deg.push_back(rad_to_deg(wrap_two_pi(e.attitude.heading)));
  };
  TrajectoryEpoch e;
  for (std::size_t i = 0; t.next(e); ++i)
    if (i % stride == 0 || i + 1 == n) add(e);
  return line;
}

std::uint64_t scan_point_count(const SurveyConfig& config) {
  std::uint64_t total = 0;
  for (const auto& path : config.files.scan) total += LasReader(path).header().point_count;
  return total;
}

}  // namespace

ProcessSummary run_process(const ProcessOptions& options, Feedback& outer_feedback) {
  std::string error;
  if (!options.validate(&error)) throw InputError(error);

  ProcessSummary summary;
  summary.out_dir = options.out_dir;
  CollectingFeedback feedback(outer_feedback, summary.warnings);
  std::vector<StageTiming>& stages = summary.stages;

  // 1. The survey (SPEC 2).
  StageClock read_clock(stages, "read survey");
  const SurveyConfig config = read_survey_config(options.survey, feedback);
  SurveyData data = read_survey_data(config, feedback);
  check_scan_files(config, data);
  read_clock.done(static_cast<double>(data.imu.size() + data.odometer.size()));

  // Everything is written into a staging folder beside out_dir and swapped in at the
  // end (io/staged_folder.hpp): out_dir holds one run's complete output, old or new.
  check_output_folder_against_inputs(options.out_dir, config.folder, survey_input_files(config));
  StagedFolder staged(options.out_dir);
  try {
    const std::filesystem::path& out = staged.path();

    // gnuplot for the report started now, while the stages before the point cloud
    // leave a core free (report/html_report.hpp, ReportAhead).
    report::ReportOptions report_options;
    report_options.shown_out_dir = staged.final_path();
    std::optional<report::ReportAhead> report_ahead;
    if (options.write_html) report_ahead.emplace(report_options);

    // 2.-3. Target observations: manual picks, or extracted from the scan with a
    // first (dead-reckoned) trajectory.
    std::vector<TargetObservation> observations = data.target_observations;
    scan::ExtractionResult extraction;
    const bool extract = observations.empty() && !config.files.scan.empty();
    if (extract) {
      StageClock dr_clock(stages, "dead reckoning");
      const Trajectory coarse = nav::dead_reckon(config, data, null_feedback());
      dr_clock.done(static_cast<double>(coarse.size()));

      StageClock ex_clock(stages, "target extraction");
      scan::ExtractionOptions extraction_options;
      extraction_options.windows.enabled = !options.extract_from_whole_scan;
      extraction = scan::extract_targets(config, data, coarse, extraction_options, feedback);
      observations = extraction.observations;
      ex_clock.done(static_cast<double>(extraction.points_read));
      feedback.info(fmt::format("targets: {} found in the scan and matched, {} bright clusters unmatched",
                                extraction.found.size(), extraction.unmatched.size()));
    }

    // 4. The estimator: filter, smoother, secondary filtering, roll, smoothing.
    // The trajectory and the dead reckoning, one epoch per INS epoch at most, are not
    // held: they stream into spill files that each consumer below reads in turn
    // (docs/architecture.md "Memory").
    StageClock nav_clock(stages, "trajectory estimation");
    SpilledTrajectories spilled;
    const nav::SolverResult nav_result =
        nav::solve_trajectory(config, data, control_observations(data.targets, observations), options.solver,
                              feedback, nav::SolverSinks{&spilled.trajectory, &spilled.dead_reckoning});
    spilled.trajectory.finish();
    spilled.dead_reckoning.finish();
    spilled.anchor_nav = nav_result.anchor_nav;
    // The sensor series are done with (the stages below take the trajectory, the
    // targets and the reference): the INS alone is 20 bytes an epoch.
    data.imu = ImuSeries{};
    data.odometer = OdometerSeries{};
    data.inclinometer.reset();
    const TrajectoryEnds& trajectory = spilled.trajectory.ends();
    nav_clock.done(static_cast<double>(trajectory.size));
    if (trajectory.size == 0) throw InputError(config.files.imu.string(), 0, "", "no trajectory could be computed");
    if (nav_result.used_controls.size() < 2) {
      const std::string why = unusable_controls_message(data.targets, observations, nav_result);
      if (!options.unreferenced) throw InputError(config.files.targets.string(), 0, "", why);
      feedback.warn("unreferenced output (--unreferenced): the trajectory and cloud are dead-reckoned from the "
                    "survey's first pose, not tied to the grid; " + why);
    }

    summary.controls_used = nav_result.used_controls;
    summary.controls_rejected = nav_result.rejected_controls;
    summary.duration_s = trajectory.last.time_s - trajectory.first.time_s;
    if (trajectory.layout.chainage) {
      summary.length_m = std::fabs(trajectory.last.chainage_m - trajectory.first.chainage_m);
    }

    // 5. Targets found in the cloud against their surveyed coordinates (SPEC 3).
    StageClock tg_clock(stages, "target check");
    const TargetTable targets =
        build_target_table(config, data, observations, extraction, nav_result, *spilled.open_trajectory());
    write_targets_csv(out / "targets.csv", targets);
    summary.checks_found = targets.checks_found;
    summary.checks_total = targets.checks_total;
    summary.check_horizontal_mean_m = targets.check_horizontal_mean_m;
    summary.check_vertical_mean_m = targets.check_vertical_mean_m;
    tg_clock.done();

    // trajectory.csv and the diagnostics the report reads (docs/architecture.md).
    // The files are independent: trajectory.csv (and .sbet) and the diagnostics are
    // written side by side, each formatting its rows on both cores.
    StageClock wr_clock(stages, "write trajectory");
    std::optional<Crs> sbet_crs;
    if (!config.survey.crs.empty()) sbet_crs.emplace(Crs::resolve(config.survey.crs, config.toml_path.string()));
    tbb::parallel_invoke(
        [&] {
          write_trajectory_csv(out / "trajectory.csv", *spilled.open_trajectory());
          if (sbet_crs)  // docs/formats.md#trajectory-sbet
            write_trajectory_sbet(out / "trajectory.sbet", *spilled.open_trajectory(), *sbet_crs);
        },
        [&] { write_diagnostics(out / "diagnostics", nav_result, spilled); });
    wr_clock.done(static_cast<double>(trajectory.size));
    // The report reads these files while the evaluation (one core) and the point stage
    // run, deviations.csv once the evaluation has written it (report/html_report.hpp,
    // ReportAhead).
    if (report_ahead) report_ahead->read_tables(out, true);

    // 6. Evaluation against the reference trajectory (SPEC 2 `reference`).
    Evaluation evaluation;
    if (data.reference && !data.reference->empty()) {
      StageClock ev_clock(stages, "evaluation");
      evaluation = nav::evaluate_trajectory(*spilled.open_trajectory(), spilled.open_dead_reckoning().get(),
                                            *data.reference, kEvaluationStepM);
      write_deviations_csv(out / "diagnostics" / "deviations.csv", evaluation);
      summary.has_reference = true;
      summary.lateral_mean_abs_m = evaluation.after_stats.lateral.mean_abs;
      summary.lateral_max_abs_m = evaluation.after_stats.lateral.max_abs;
      summary.vertical_mean_abs_m = evaluation.after_stats.vertical.mean_abs;
      summary.vertical_max_abs_m = evaluation.after_stats.vertical.max_abs;
      ev_clock.done(static_cast<double>(evaluation.after.size()));
    }

    if (report_ahead) report_ahead->deviations_written();

    // 7. The point cloud.
    scan::CloudResult cloud;
    std::future<void> views_written;  // diagnostics/cloud_views.json
    if (options.write_cloud && !config.files.scan.empty()) {
      StageClock cl_clock(stages, "point cloud");
      const std::uint64_t points = scan_point_count(config);
      scan::CloudOptions cloud_options;
      cloud_options.out_dir = out;
      cloud_options.drop_outside_trajectory = true;  // counted under "outside_trajectory", never placed
      cloud_options.tile_length_m = options.tile_length_m;
      cloud_options.unrolled = options.unrolled;
      cloud_options.laz = options.laz;
      cloud_options.point_source_id = options.survey_number;
      std::unique_ptr<ViewObserver> views;
      if (options.write_html) {
        report::TrackLine track = track_line(*spilled.open_trajectory());
        std::vector<report::TargetRow> rows = report::read_targets_csv(out / "targets.csv");
        for (auto& row : rows) row.chainage_m = report::interpolate(track.time_s, track.chainage_m, row.time_s);
        views = std::make_unique<ViewObserver>(report::plan_cloud_views(std::move(track), rows), points);
        cloud_options.observer = views.get();
      }
      // The poses from the spill, read once alongside the scan (scan/cloud.hpp).
      const scan::TrajectoryOpener open_trajectory = [&] {
        return std::unique_ptr<TrajectorySource>(spilled.trajectory.open());
      };
      cloud = scan::write_point_cloud(config, open_trajectory, cloud_options, feedback);
      if (views) {
        report::CloudViews gathered = views->finish();
        gathered.tiles_read = cloud.tiles.size();
        report_ahead->set_cloud_views(report::as_stored(gathered));
        // Its JSON (a few MB of rasters) is written beside report.json and the page,
        // which take the views from memory; done before the folder is committed.
        views_written = std::async(std::launch::async, [&out, views = std::move(gathered)] {
          report::write_cloud_views_json(out / "diagnostics" / "cloud_views.json", views);
        });
      }
      cl_clock.done(static_cast<double>(cloud.points_in));
      summary.points_in = cloud.points_in;
      summary.points_out = cloud.points_out;
      check_points_inside_trajectory(config, cloud);
      if (cloud.points_out != cloud.points_in && cloud.filtered.empty()) {
        throw std::runtime_error(fmt::format("point cloud lost {} points without a reason",
                                             cloud.points_in - cloud.points_out));
      }
    }

    // 8. report.json, then report.html from the folder.
    ReportInputs inputs{config, data, nav_result, trajectory, targets, extraction, cloud, evaluation, summary};
    write_report_json(out / "report.json", inputs, options);
    if (options.write_html) {
      const auto t0 = Clock::now();
      const double cpu0 = cpu_seconds_used();
      report::write_html_report(out, report_options, feedback, report_ahead ? &*report_ahead : nullptr);
      summary.report_html = staged.final_path() / "report.html";
      stages.push_back(
          {"report", std::chrono::duration<double>(Clock::now() - t0).count(), 0.0, cpu_seconds_used() - cpu0});
      // The stage list in report.json is final except for the report's own time.
      write_report_json(out / "report.json", inputs, options);
    }
    if (views_written.valid()) views_written.get();
    staged.commit();
  } catch (const OutputError& e) {
    // Name the path the user asked for, not the staging folder beside it.
    throw staged.shown_as_final(e);
  }
  return summary;
}

}  // namespace tmls::pipeline

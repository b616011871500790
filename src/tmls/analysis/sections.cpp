#include "tmls/analysis/sections.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "tmls/core/chainage.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/trajectory_csv.hpp"

namespace tmls::analysis {

namespace fs = std::filesystem;

SectionsRun compute_sections(const SectionsOptions& options, Feedback& feedback) {
  std::string why;
  if (!options.fit.is_valid(&why)) throw InputError("sections: " + why);
  if (!(options.thickness_m > 0.0 && options.thickness_m <= 2.0)) {
    throw InputError("", 0, "--thickness", fmt::format("expected a thickness in (0, 2] m, found {}", options.thickness_m));
  }
  SectionsRun run;
  run.thickness_m = options.thickness_m;
  // Inputs first, so that a bad design or envelope file fails before any work.
  if (!options.design_file.empty()) run.design = read_design_toml(options.design_file);
  if (!options.envelope_file.empty()) run.envelope = read_envelope_csv(options.envelope_file);

  // 1. Trajectory and section frames.
  const fs::path trajectory_path = options.out_dir / "trajectory.csv";
  if (!fs::exists(trajectory_path)) throw InputError(trajectory_path.string(), 0, "", "no such file (the output folder of `tmls process`)");
  const Trajectory trajectory = read_trajectory_csv(trajectory_path);
  if (!trajectory.has_chainage()) throw InputError(trajectory_path.string(), 1, "chainage_m", "expected a chainage_m column");
  const ChainageSpan span = chainage_span(trajectory);
  std::vector<double> chainages;
  if (options.every_m > 0.0) {
    chainages = chainages_every(span, options.every_m);
  } else {
    chainages = options.at_m;
    for (double c : chainages) {
      if (!span.contains(c)) {
        throw InputError("", 0, "--at",
                         fmt::format("{} is outside the survey, which runs from {} to {}", format_chainage(c),
                                     format_chainage(span.min_m), format_chainage(span.max_m)));
      }
    }
  }
  std::sort(chainages.begin(), chainages.end());
  chainages.erase(std::unique(chainages.begin(), chainages.end()), chainages.end());
  if (chainages.empty()) throw InputError("", 0, "--every", "no section chainage inside the survey");
  std::vector<SectionFrame> frames;
  frames.reserve(chainages.size());
  for (double c : chainages) frames.push_back(*section_frame_at(trajectory, c));

  // 2. Cut.
  CutOptions cut;
  cut.thickness_m = options.thickness_m;
  std::vector<CutSection> cuts;
  {
    ProgressScope progress(feedback, "cutting sections", 0);
    cuts = cut_sections(list_tiles(options.out_dir), frames, cut);
  }

  // 3 and 4. Fit, design deviation, clearance: per section, in parallel.
  run.sections.resize(frames.size());
  tbb::parallel_for(std::size_t{0}, frames.size(), [&](std::size_t k) {
    SectionResult& s = run.sections[k];
    s.frame = frames[k];
    s.cut = std::move(cuts[k]);
    s.fit = fit_lining(s.cut.points, options.fit);
    if (run.design) {
      s.design_axis = design_axis_at(*run.design, s.frame);
      if (s.design_axis && s.fit.status == SectionStatus::Ok) {
        s.design_deviation_m.assign(s.cut.points.size(), std::numeric_limits<float>::quiet_NaN());
        for (std::size_t i = 0; i < s.cut.points.size(); ++i) {
          if (s.fit.lining[i]) s.design_deviation_m[i] = static_cast<float>(design_deviation(*run.design, *s.design_axis, s.cut.points[i]));
        }
      }
    }
    if (run.envelope) s.clearance = section_clearance(s.frame, s.cut.points, *run.envelope);
  });
  for (const SectionResult& s : run.sections) {
    if (s.fit.status != SectionStatus::Ok) {
      feedback.warn(fmt::format("section {}: {} ({})", format_chainage(s.frame.chainage_m), status_name(s.fit.status), s.fit.reason));
    }
    if (run.design && !s.design_axis) {
      feedback.warn(fmt::format("section {}: beyond the ends of the design alignment", format_chainage(s.frame.chainage_m)));
    }
  }
  return run;
}

}  // namespace tmls::analysis

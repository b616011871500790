#pragma once
// `tmls sections OUT`: cross-sections of a processed survey, their robust circle and
// ellipse, and, when given, the deviation from a design and the clearance of a
// kinematic envelope (docs/analysis.md, files in docs/formats.md#sections).
#include <filesystem>
#include <optional>
#include <vector>

#include "tmls/analysis/clearance.hpp"
#include "tmls/analysis/design.hpp"
#include "tmls/analysis/lining_fit.hpp"
#include "tmls/analysis/section_cutter.hpp"
#include "tmls/core/feedback.hpp"

namespace tmls::analysis {

struct SectionsOptions {
  std::filesystem::path out_dir;        // the output folder of `tmls process`
  double every_m = 0.0;                 // > 0: a section every every_m of chainage
  std::vector<double> at_m;             // or these chainages
  double thickness_m = 0.10;
  std::filesystem::path design_file;    // optional
  std::filesystem::path envelope_file;  // optional
  LiningFitOptions fit;
  std::size_t map_bins = 180;           // deviation map: bins round the lining (2 deg)
};

struct SectionResult {
  SectionFrame frame;
  CutSection cut;
  LiningFit fit;
  std::optional<DesignAxis> design_axis;
  std::vector<float> design_deviation_m;    // per point; NaN for points that are not lining
  std::optional<SectionClearance> clearance;
};

struct SectionsRun {
  std::vector<SectionResult> sections;      // in chainage order
  std::optional<Design> design;
  std::optional<Envelope> envelope;
  double thickness_m = 0.0;
};

// Stages: 1. trajectory and the section frames, 2. cut the tiles, 3. fit each section,
// 4. design deviation and clearance. InputError for chainages outside the survey.
SectionsRun compute_sections(const SectionsOptions& options, Feedback& feedback = null_feedback());

// 5. OUT/sections/, staged in a temporary folder beside it and renamed into place.
void write_sections(const std::filesystem::path& out_dir, const SectionsRun& run, const SectionsOptions& options);

}  // namespace tmls::analysis

#pragma once
// The survey's CRS applied to its configuration (docs/formats.md#crs): the name and
// WKT for the outputs, and grid_convergence_deg / grid_scale_factor from PROJ at the
// survey area (the mean of the targets.csv coordinates) when survey.toml leaves them
// out; when it gives them and PROJ's differ, a warning gives both (the given ones
// are used: a project grid may carry its own scale).
#include "tmls/core/feedback.hpp"
#include "tmls/io/survey.hpp"

namespace tmls {

// Differences below these are rounding in survey.toml, not a disagreement.
constexpr double kConvergenceToleranceDeg = 1e-4;  // 0.36", 0.02 mm at 10 m
constexpr double kScaleTolerance = 1e-6;           // 1 mm/km

// Throws InputError (survey.toml, key crs) for a CRS that PROJ does not know.
void apply_survey_crs(SurveyConfig& config, Feedback& feedback);

}  // namespace tmls

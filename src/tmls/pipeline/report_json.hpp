#pragma once
// report.json (SPEC 3, extended in docs/architecture.md): the machine-readable twin
// of report.html.
#include <filesystem>

#include "tmls/io/survey.hpp"
#include "tmls/nav/solver.hpp"
#include "tmls/pipeline/diagnostics.hpp"
#include "tmls/pipeline/process.hpp"
#include "tmls/pipeline/target_table.hpp"
#include "tmls/scan/cloud.hpp"
#include "tmls/scan/targets.hpp"

namespace tmls::pipeline {

struct ReportInputs {
  const SurveyConfig& config;
  const SurveyData& data;
  const nav::SolverResult& nav;
  const TrajectoryEnds& trajectory;   // of the estimated trajectory (nav::SolverSinks)
  const TargetTable& targets;
  const scan::ExtractionResult& extraction;
  const scan::CloudResult& cloud;
  const Evaluation& evaluation;
  const ProcessSummary& summary;
};

void write_report_json(const std::filesystem::path& path, const ReportInputs& inputs, const ProcessOptions& options);

}  // namespace tmls::pipeline

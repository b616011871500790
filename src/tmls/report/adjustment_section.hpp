#pragma once
// What the adjustment says about its own model, from report.json "adjustment"
// (docs/formats.md#reportjson, docs/report.md "Adjustment statistics"): the
// a-posteriori variance factor against its chi-square bound, the normalised residual of
// every control, the calibration quantities estimated from the data, the steps found in
// the data and the findings with their likely cause.
//
// The verdict rule (docs/report.md): a bad finding, or more than one rejected control,
// makes the survey NOT GOOD, with the likely cause in words (odometer lever arm,
// odometer scale, heading, ...) rather than a list of gross errors: one bad control is a
// gross error, several at once are the sign of a model that does not fit.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace tmls::report {

struct AdjustmentVerdict {
  bool not_good = false;
  std::string line;                  // HTML: the cause in words
  std::vector<std::string> remarks;  // HTML: further findings, the sigma scaling
};

// `rejected_controls`: the ids of the controls the adjustment rejected (targets.csv).
AdjustmentVerdict adjustment_verdict(const nlohmann::json& report, const std::vector<std::string>& rejected_controls);

// The "Adjustment statistics" part of the report page (HTML appended to `html`).
void adjustment_section(std::string& html, const nlohmann::json& report);

}  // namespace tmls::report

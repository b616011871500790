#pragma once
// What the report reads: the output folder of `tmls process` (docs/architecture.md,
// "Output folder"). Every part is optional: what is missing or unreadable is listed
// in `problems` and the report says so instead of failing.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace tmls::report {

// The numeric columns of one CSV file, by header name; empty or text cells are NaN.
struct CsvTable {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;
  bool loaded = false;

  std::size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
  // nullptr when the column is not in the file.
  const std::vector<double>* column(std::string_view name) const;
  bool has(std::string_view name) const { return column(name) != nullptr; }
};

// Reads every column (header after any '#' lines), keeping every `stride`-th row
// (and the last). Throws InputError (file, line, column) on a malformed file; of the
// rows left out, only the number of fields is checked, their numbers are not read.
CsvTable read_csv_table(const std::filesystem::path& path, std::size_t stride = 1);

// Roughly how many rows a CSV file holds, from its size (for choosing a stride).
std::size_t estimate_csv_rows(const std::filesystem::path& path);

// One row of targets.csv (SPEC 3); numbers NaN when the target was not found.
struct TargetRow {
  std::string id, role, status;  // role control|check; status used|rejected|check|not_found
  double time_s = 0.0;
  double east_m = 0.0, north_m = 0.0, height_m = 0.0;
  double d_east_m = 0.0, d_north_m = 0.0, d_height_m = 0.0;
  double chainage_m = 0.0;       // from the trajectory at time_s (NaN when unknown)
  std::string reason;            // rejection reason from report.json, if any
  bool found() const;
  double horizontal_m() const;   // sqrt(dE^2 + dN^2)
};

std::vector<TargetRow> read_targets_csv(const std::filesystem::path& path);

struct OutputFolder {
  std::filesystem::path dir;
  nlohmann::json report;          // report.json; null when missing
  CsvTable trajectory;            // trajectory.csv (decimated for plotting)
  CsvTable dead_reckoning;        // diagnostics/dead_reckoning.csv
  CsvTable error_states;          // diagnostics/error_states.csv
  CsvTable roll;                  // diagnostics/roll.csv
  CsvTable attitude_smoothing;    // diagnostics/attitude_smoothing.csv
  CsvTable deviations;            // diagnostics/deviations.csv (only with a reference)
  std::vector<TargetRow> targets; // targets.csv
  bool has_targets = false;
  std::vector<std::filesystem::path> tiles;  // cloud/*.las, by name
  std::vector<std::string> problems;         // one line per missing or unreadable file
  std::vector<std::string> table_problems;   // those of the six tables above, in their order
};

// Never throws for a missing or malformed file (it goes to `problems`); `max_rows`
// bounds the rows kept from each long CSV. `tables_read_before`: a reading of the same
// folder whose six tables (trajectory.csv and the diagnostics, with their problems)
// are taken (moved out) instead of being read again, as `tmls process` does once
// they are written (html_report.hpp, ReportAhead); the rest is read.
OutputFolder read_output_folder(const std::filesystem::path& dir, std::size_t max_rows = 20000,
                                OutputFolder* tables_read_before = nullptr);

// Only the six tables of read_output_folder (trajectory.csv and the diagnostics),
// with their problems in table_problems, read as it reads them; the rest is left
// empty. `one_thread`: read one after the other (else trajectory.csv on a thread of
// its own). `before_deviations`, when given, is called before diagnostics/deviations.csv,
// the last, is read (html_report.hpp, ReportAhead: the others are read while it is
// being written).
OutputFolder read_output_tables(const std::filesystem::path& dir, std::size_t max_rows = 20000, bool one_thread = false,
                                const std::function<void()>& before_deviations = {});

// Linear interpolation of `y` at `x` over rising `xs` (clamped at the ends).
double interpolate(const std::vector<double>& xs, const std::vector<double>& ys, double x);

}  // namespace tmls::report

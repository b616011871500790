#include "tmls/report/output_folder.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <future>
#include <limits>

#include "tmls/core/error.hpp"
#include "tmls/core/numbers.hpp"
#include "tmls/io/csv.hpp"

namespace tmls::report {
namespace fs = std::filesystem;
namespace {

std::string trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return std::string(s);
}

// The header fields: the first line that is neither blank nor a '#' comment.
std::vector<std::string> read_header(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), 0, "", "cannot open");
  std::string line;
  while (std::getline(in, line)) {
    const std::string t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    std::vector<std::string> names;
    std::size_t start = 0;
    for (;;) {
      const std::size_t comma = t.find(',', start);
      names.push_back(trim(std::string_view(t).substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    return names;
  }
  throw InputError(path.string(), 0, "", "no header line");
}

double cell_number(const CsvReader& r, std::size_t k) {
  if (r.is_empty(k)) return kNaN;
  return r.number(k);
}

}  // namespace

const std::vector<double>* CsvTable::column(std::string_view name) const {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return &columns[i];
  }
  return nullptr;
}

std::size_t estimate_csv_rows(const fs::path& path) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  return ec ? 0 : static_cast<std::size_t>(size / 60);
}

CsvTable read_csv_table(const fs::path& path, std::size_t stride) {
  if (stride == 0) stride = 1;
  std::vector<std::string> names = read_header(path);
  std::vector<std::string> unique;
  for (const auto& n : names) {
    if (!n.empty() && std::find(unique.begin(), unique.end(), n) == unique.end()) unique.push_back(n);
  }
  CsvReader reader(path, {}, unique);
  CsvTable table;
  table.names = unique;
  table.columns.resize(unique.size());
  std::vector<bool> text(unique.size(), false);
  // The numbers of a row between the kept ones are not read (its fields are still
  // counted): its cells' text is kept instead, as the row may be the last, which is kept.
  std::vector<std::string> skipped(unique.size());
  std::size_t row = 0;
  bool last_kept = true;
  auto keep = [&](std::size_t k, double v) { table.columns[k].push_back(v); };
  while (reader.next()) {
    last_kept = row % stride == 0;
    for (std::size_t k = 0; k < unique.size(); ++k) {
      if (text[k]) {
        if (last_kept) keep(k, kNaN);
        continue;
      }
      if (!last_kept) {
        skipped[k].assign(reader.raw(k));
        continue;
      }
      try {
        keep(k, cell_number(reader, k));
      } catch (const InputError&) {
        if (row != 0) throw;   // a column that began numeric must stay numeric
        text[k] = true;        // a text column (an id): not plotted
        keep(k, kNaN);
      }
    }
    ++row;
  }
  if (!last_kept && row > 0) {
    const std::size_t line = reader.line();
    for (std::size_t k = 0; k < unique.size(); ++k) {
      if (text[k] || skipped[k].empty()) {
        keep(k, kNaN);
        continue;
      }
      std::string problem;
      keep(k, csv_field_number(skipped[k], &problem));
      if (!problem.empty()) throw InputError(path.string(), line, unique[k], problem);
    }
  }
  table.loaded = true;
  return table;
}

bool TargetRow::found() const { return std::isfinite(east_m) && std::isfinite(d_east_m); }

double TargetRow::horizontal_m() const { return std::hypot(d_east_m, d_north_m); }

std::vector<TargetRow> read_targets_csv(const fs::path& path) {
  enum Col { id, role, status, time_s, east, north, height, de, dn, dh };
  CsvReader r(path, {"id", "role", "status"},
              {"time_s", "east_m", "north_m", "height_m", "d_east_m", "d_north_m", "d_height_m"});
  std::vector<TargetRow> rows;
  while (r.next()) {
    TargetRow t;
    t.id = std::string(r.text(id));
    t.role = std::string(r.text(role));
    t.status = std::string(r.text(status));
    t.time_s = cell_number(r, time_s);
    t.east_m = cell_number(r, east);
    t.north_m = cell_number(r, north);
    t.height_m = cell_number(r, height);
    t.d_east_m = cell_number(r, de);
    t.d_north_m = cell_number(r, dn);
    t.d_height_m = cell_number(r, dh);
    t.chainage_m = kNaN;
    rows.push_back(std::move(t));
  }
  return rows;
}

double interpolate(const std::vector<double>& xs, const std::vector<double>& ys, double x) {
  if (xs.empty() || ys.size() != xs.size() || !std::isfinite(x)) return kNaN;
  if (x <= xs.front()) return ys.front();
  if (x >= xs.back()) return ys.back();
  const auto it = std::upper_bound(xs.begin(), xs.end(), x);
  const std::size_t i = static_cast<std::size_t>(it - xs.begin());
  const double x0 = xs[i - 1], x1 = xs[i];
  const double f = x1 > x0 ? (x - x0) / (x1 - x0) : 0.0;
  return ys[i - 1] + f * (ys[i] - ys[i - 1]);
}

namespace {

// The six tables read_output_tables reads, with their problems.
void take_tables(OutputFolder from, OutputFolder& to) {
  to.trajectory = std::move(from.trajectory);
  to.dead_reckoning = std::move(from.dead_reckoning);
  to.error_states = std::move(from.error_states);
  to.roll = std::move(from.roll);
  to.attitude_smoothing = std::move(from.attitude_smoothing);
  to.deviations = std::move(from.deviations);
  to.table_problems = std::move(from.table_problems);
}

}  // namespace

OutputFolder read_output_tables(const fs::path& dir, std::size_t max_rows, bool one_thread,
                                const std::function<void()>& before_deviations) {
  OutputFolder out;
  out.dir = dir;
  // Each table with the problem it had (empty: none), so that the long files can be
  // read on two threads and their problems still listed in this order.
  struct Load {
    CsvTable OutputFolder::*table;
    std::string rel;
    bool decimate, quiet_when_missing;
    std::string problem;
  };
  auto load = [&](Load& l) {
    const fs::path p = dir / l.rel;
    std::error_code exists_ec;
    if (!fs::exists(p, exists_ec)) {
      if (!l.quiet_when_missing) l.problem = "missing";
      return;
    }
    try {
      std::size_t stride = 1;
      if (l.decimate && max_rows > 0) stride = std::max<std::size_t>(1, estimate_csv_rows(p) / max_rows);
      out.*l.table = read_csv_table(p, stride);
    } catch (const std::exception& e) {
      l.problem = fmt::format("unreadable ({})", e.what());
      out.*l.table = CsvTable{};
    }
  };
  std::vector<Load> loads = {
      {&OutputFolder::trajectory, "trajectory.csv", true, false, {}},
      {&OutputFolder::dead_reckoning, "diagnostics/dead_reckoning.csv", true, false, {}},
      {&OutputFolder::error_states, "diagnostics/error_states.csv", true, false, {}},
      {&OutputFolder::roll, "diagnostics/roll.csv", true, false, {}},
      {&OutputFolder::attitude_smoothing, "diagnostics/attitude_smoothing.csv", false, false, {}},
      // deviations.csv exists only when the survey names a reference: not a problem.
      {&OutputFolder::deviations, "diagnostics/deviations.csv", true, true, {}},
  };
  const std::size_t deviations = loads.size() - 1;
  if (one_thread) {
    for (std::size_t k = 0; k < deviations; ++k) load(loads[k]);
  } else {
    // trajectory.csv, the longest, on a thread of its own (the others are read meanwhile).
    auto trajectory = std::async(std::launch::async, [&] { load(loads[0]); });
    for (std::size_t k = 1; k < deviations; ++k) load(loads[k]);
    trajectory.get();
  }
  if (before_deviations) before_deviations();
  load(loads[deviations]);
  for (const Load& l : loads) {
    if (!l.problem.empty()) out.table_problems.push_back(fmt::format("{}: {}", l.rel, l.problem));
  }
  return out;
}

OutputFolder read_output_folder(const fs::path& dir, std::size_t max_rows, OutputFolder* tables_read_before) {
  OutputFolder out;
  out.dir = dir;
  auto problem = [&](const std::string& file, const std::string& what) {
    out.problems.push_back(fmt::format("{}: {}", file, what));
  };
  std::error_code ec;

  const fs::path json_path = dir / "report.json";
  if (!fs::exists(json_path, ec)) {
    problem("report.json", "missing");
  } else {
    try {
      std::ifstream in(json_path);
      out.report = nlohmann::json::parse(in);
      if (!out.report.is_object()) {
        problem("report.json", "not a JSON object");
        out.report = nullptr;
      }
    } catch (const std::exception& e) {
      problem("report.json", fmt::format("unreadable ({})", e.what()));
      out.report = nullptr;
    }
  }

  take_tables(tables_read_before ? std::move(*tables_read_before) : read_output_tables(dir, max_rows), out);
  out.problems.insert(out.problems.end(), out.table_problems.begin(), out.table_problems.end());

  const fs::path targets_path = dir / "targets.csv";
  if (!fs::exists(targets_path, ec)) {
    problem("targets.csv", "missing");
  } else {
    try {
      out.targets = read_targets_csv(targets_path);
      out.has_targets = true;
    } catch (const std::exception& e) {
      problem("targets.csv", fmt::format("unreadable ({})", e.what()));
    }
  }
  // Chainage of each target from the trajectory at its time; rejection reasons.
  const auto* t = out.trajectory.column("time_s");
  const auto* c = out.trajectory.column("chainage_m");
  for (auto& target : out.targets) {
    if (t && c) target.chainage_m = interpolate(*t, *c, target.time_s);
  }
  if (out.report.is_object()) {
    try {
      const auto& rejected = out.report.at("targets").at("control").at("rejected");
      for (const auto& r : rejected) {
        const std::string id = r.value("id", "");
        for (auto& target : out.targets) {
          if (target.id == id) target.reason = r.value("reason", "");
        }
      }
    } catch (const std::exception&) {
      // no rejections listed
    }
  }

  const fs::path cloud = dir / "cloud";
  // No cloud and no point read (`tmls process --no-cloud`): nothing is missing.
  const bool cloud_skipped = out.report.is_object() && out.report.contains("points") &&
                             out.report["points"].is_object() && out.report["points"].value("in", -1) == 0;
  if (!fs::is_directory(cloud, ec)) {
    if (!cloud_skipped) problem("cloud/", "missing");
  } else {
    for (const auto& entry : fs::directory_iterator(cloud, ec)) {
      const auto ext = entry.path().extension().string();
      if (entry.is_regular_file() && (ext == ".las" || ext == ".LAS" || ext == ".laz" || ext == ".LAZ")) out.tiles.push_back(entry.path());
    }
    std::sort(out.tiles.begin(), out.tiles.end());
    if (out.tiles.empty()) problem("cloud/", "no LAS or LAZ tiles");
  }
  return out;
}

}  // namespace tmls::report

// tmls calibrate scanner|imu|inclinometer FILE [--apply SURVEY] (SPEC 5,
// docs/formats.md#calibration-files).
// Prints the [calibration] lines as TOML, each followed by its standard deviation as a
// comment, then the residual tables (also as comments, so the whole output is TOML).
// docs/calibration.md explains the method and the accuracy to expect.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>

#include <unistd.h>

#include "commands.hpp"
#include "tmls/calib/calibration_files.hpp"
#include "tmls/calib/imu_mounting.hpp"
#include "tmls/calib/inclinometer_zero.hpp"
#include "tmls/calib/scanner_calibration.hpp"
#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/sim/calibration_data.hpp"

namespace tmls::cli {
namespace {

namespace fs = std::filesystem;
using namespace tmls::calib;

struct CalibrateOptions {
  std::string kind;
  std::string file;
  std::string apply;
  double station_sigma_mm = 1.0;
  double scanner_sigma_mm = 0.5;
  double body_sigma_mm = 0.0;
  double ins_sigma_deg = 0.005;
  double inclinometer_sigma_deg = 0.005;
  double grid_convergence_deg = 0.0;
  // Hidden, for tests/cli/calib_cli.sh: write simulated SPEC 5 files and print the truth.
  std::string simulate_into;
  unsigned seed = 1;
};

std::string vec_line(const char* key, double a, double b, double c, const char* fmt_spec) {
  return fmt::format("{} = [{}, {}, {}]\n", key, fmt::format(fmt::runtime(fmt_spec), a),
                     fmt::format(fmt::runtime(fmt_spec), b), fmt::format(fmt::runtime(fmt_spec), c));
}

std::string flag(const PointResidual& r) { return r.flagged ? "  > 3 sigma" : ""; }

std::string residual_table_mm(const char* title, const RigidFit& fit, const std::vector<PointResidual>& rows) {
  std::string out = fmt::format("#\n# {}: residuals in the station frame (station - fit), mm; sigma0 {:.2f} "
                                "(redundancy {}), rms {:.2f} mm\n", title, fit.sigma0, fit.redundancy, 1e3 * fit.rms_m);
  out += fmt::format("# {:<10} {:>8} {:>8} {:>8} {:>8} {:>10}\n", "id", "d_x", "d_y", "d_z", "|d|", "max/sigma");
  for (const PointResidual& r : rows)
    out += fmt::format("# {:<10} {:>8.2f} {:>8.2f} {:>8.2f} {:>8.2f} {:>10.1f}{}\n", r.id, 1e3 * r.residual.x(),
                       1e3 * r.residual.y(), 1e3 * r.residual.z(), 1e3 * r.residual.norm(), r.max_normalised, flag(r));
  return out;
}

std::string print_scanner(const ScannerCalibration& c) {
  const Vec3 sl = c.lever_arm_sigma_m(), sb = c.boresight_sigma_rad();
  std::string out;
  out += vec_line("scanner_lever_arm_m", c.lever_arm_body.x(), c.lever_arm_body.y(), c.lever_arm_body.z(), "{:.4f}");
  out += fmt::format("#   sigma_m = [{:.4f}, {:.4f}, {:.4f}]\n", sl.x(), sl.y(), sl.z());
  out += vec_line("scanner_boresight_deg", rad_to_deg(c.boresight.roll), rad_to_deg(c.boresight.pitch),
                  rad_to_deg(c.boresight.heading), "{:.4f}");
  out += fmt::format("#   sigma_deg = [{:.4f}, {:.4f}, {:.4f}]   (roll, pitch, heading of s in b)\n",
                     rad_to_deg(sb[0]), rad_to_deg(sb[1]), rad_to_deg(sb[2]));
  out += residual_table_mm("wall reflectors (scanner -> station)", c.station_scanner, c.wall_residuals);
  out += residual_table_mm("trolley reflectors (body -> station)", c.station_body, c.trolley_residuals);
  return out;
}

std::string print_imu(const ImuCalibration& c) {
  const Vec3 s = c.sigma_rad();
  const double n = static_cast<double>(c.setups.size());
  std::string out;
  out += vec_line("imu_mounting_deg", rad_to_deg(c.mounting.roll), rad_to_deg(c.mounting.pitch),
                  rad_to_deg(c.mounting.heading), "{:.4f}");
  out += fmt::format("#   sigma_deg = [{:.4f}, {:.4f}, {:.4f}]   (roll, pitch, heading of i in b; mean of {} setups)\n",
                     rad_to_deg(s[0]), rad_to_deg(s[1]), rad_to_deg(s[2]), c.setups.size());
  if (c.setups.size() > 1)
    out += fmt::format("#   spread_deg = [{:.4f}, {:.4f}, {:.4f}]   (std over setups; predicted for one setup "
                       "[{:.4f}, {:.4f}, {:.4f}]; spread / sqrt(N) = [{:.4f}, {:.4f}, {:.4f}])\n",
                       rad_to_deg(c.spread_rad[0]), rad_to_deg(c.spread_rad[1]), rad_to_deg(c.spread_rad[2]),
                       rad_to_deg(c.setup_sigma_rad[0]), rad_to_deg(c.setup_sigma_rad[1]),
                       rad_to_deg(c.setup_sigma_rad[2]), rad_to_deg(c.spread_rad[0] / std::sqrt(n)),
                       rad_to_deg(c.spread_rad[1] / std::sqrt(n)), rad_to_deg(c.spread_rad[2] / std::sqrt(n)));
  out += "#\n# setups: trolley attitude from A, B, C and INS (heading, pitch, roll), mounting (roll, pitch, heading), "
         "mounting - mean; degrees\n";
  out += fmt::format("# {:<8} {:>9} {:>8} {:>8} | {:>9} {:>8} {:>8} | {:>8} {:>8} {:>8} | {:>8} {:>8} {:>8} {:>9}\n",
                     "setup", "heading", "pitch", "roll", "heading", "pitch", "roll", "roll", "pitch", "heading",
                     "d_roll", "d_pitch", "d_head", "max/sigma");
  for (const ImuSetupResult& r : c.setups)
    out += fmt::format(
        "# {:<8} {:>9.4f} {:>8.4f} {:>8.4f} | {:>9.4f} {:>8.4f} {:>8.4f} | {:>8.4f} {:>8.4f} {:>8.4f} | {:>8.4f} "
        "{:>8.4f} {:>8.4f} {:>9.1f}{}\n",
        r.setup, rad_to_deg(r.attitude_nav_body.heading), rad_to_deg(r.attitude_nav_body.pitch),
        rad_to_deg(r.attitude_nav_body.roll), rad_to_deg(r.attitude_nav_imu.heading),
        rad_to_deg(r.attitude_nav_imu.pitch), rad_to_deg(r.attitude_nav_imu.roll), rad_to_deg(r.mounting.roll),
        rad_to_deg(r.mounting.pitch), rad_to_deg(r.mounting.heading), rad_to_deg(r.residual.residual[0]),
        rad_to_deg(r.residual.residual[1]), rad_to_deg(r.residual.residual[2]), r.residual.max_normalised,
        flag(r.residual));
  return out;
}

std::string print_inclinometer(const InclinometerCalibration& c) {
  std::string out;
  out += fmt::format("inclinometer_zero_deg = [{:.4f}, {:.4f}]\n", rad_to_deg(c.zero_roll_rad),
                     rad_to_deg(c.zero_pitch_rad));
  out += fmt::format("#   sigma_deg = [{:.4f}, {:.4f}]   (roll, pitch; {} forward, {} reverse readings)\n",
                     rad_to_deg(c.sigma_rad), rad_to_deg(c.sigma_rad), c.forward_count, c.reverse_count);
  out += fmt::format("#   tilt of the spot facing forward: roll {:.4f} deg, pitch {:.4f} deg\n",
                     rad_to_deg(c.tilt_roll_rad), rad_to_deg(c.tilt_pitch_rad));
  if (c.forward_count + c.reverse_count > 2)
    out += fmt::format("#   scatter of one reading: roll {:.4f} deg, pitch {:.4f} deg\n",
                       rad_to_deg(c.scatter_roll_rad), rad_to_deg(c.scatter_pitch_rad));
  out += "#\n# readings: reading - mean of its face, degrees\n";
  out += fmt::format("# {:<6} {:<8} {:>9} {:>9} {:>10}\n", "line", "face", "d_roll", "d_pitch", "max/sigma");
  for (const InclinometerResidual& r : c.residuals)
    out += fmt::format("# {:<6} {:<8} {:>9.4f} {:>9.4f} {:>10.1f}{}\n", r.line,
                       r.face == Face::forward ? "forward" : "reverse", rad_to_deg(r.residual.residual[0]),
                       rad_to_deg(r.residual.residual[1]), r.residual.max_normalised, flag(r.residual));
  return out;
}

// survey.toml.bak-YYYYMMDDTHHMMSSZ beside it (a counter if taken), then the new file.
// The values written are those printed (0.1 mm, 0.0001 deg), so that the survey and the
// printout agree; the rounding is far below the sigmas.
double round_m(double v) { return std::round(v * 1e4) / 1e4; }
double round_rad(double v) { return deg_to_rad(std::round(rad_to_deg(v) * 1e4) / 1e4); }
MountingAngles rounded(const MountingAngles& m) { return {round_rad(m.roll), round_rad(m.pitch), round_rad(m.heading)}; }

void apply_to_survey(SurveyConfig config, Context& ctx, const std::optional<ScannerCalibration>& scanner,
                     const std::optional<ImuCalibration>& imu,
                     const std::optional<InclinometerCalibration>& inclinometer) {
  if (scanner) {
    const Vec3& l = scanner->lever_arm_body;
    config.calibration.scanner_lever_arm_body = Vec3(round_m(l.x()), round_m(l.y()), round_m(l.z()));
    config.calibration.scanner_boresight = rounded(scanner->boresight);
  }
  if (imu) config.calibration.imu_mounting = rounded(imu->mounting);
  if (inclinometer) {
    config.calibration.inclinometer_zero_roll_rad = round_rad(inclinometer->zero_roll_rad);
    config.calibration.inclinometer_zero_pitch_rad = round_rad(inclinometer->zero_pitch_rad);
  }
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &utc);
  fs::path backup = config.toml_path.string() + ".bak-" + stamp;
  for (int k = 2; fs::exists(backup); ++k) backup = config.toml_path.string() + ".bak-" + stamp + "-" + std::to_string(k);
  // The new file is written beside the old one and read back with the survey reader
  // (with its range checks) before it replaces it: --apply never writes a survey.toml
  // that `tmls process` would refuse.
  const fs::path candidate = config.toml_path.parent_path() / fmt::format(".{}.new-{}", config.toml_path.filename().string(), ::getpid());
  write_survey_config(config, candidate);
  try {
    read_survey_config(candidate);
  } catch (const InputError& e) {
    std::error_code ec;
    fs::remove(candidate, ec);
    throw InputError(config.toml_path.string(), 0, "",
                     fmt::format("not changed: the calibration determined is not plausible ({})", e.message()));
  }
  fs::copy_file(config.toml_path, backup);
  fs::rename(candidate, config.toml_path);
  ctx.fb().info(fmt::format("calibration written into {} (the previous file is {})", config.toml_path.string(),
                            backup.string()));
}

void run(const CalibrateOptions& o, Context& ctx) {
  if (!o.simulate_into.empty()) {
    sim::CalibrationTruth truth;
    sim::CalibrationNoise noise;
    noise.station_m = 1e-3 * o.station_sigma_mm;
    noise.scanner_m = 1e-3 * o.scanner_sigma_mm;
    noise.body_m = 1e-3 * o.body_sigma_mm;
    noise.ins_rad = deg_to_rad(o.ins_sigma_deg);
    noise.inclinometer_rad = deg_to_rad(o.inclinometer_sigma_deg);
    fs::create_directories(o.simulate_into);
    sim::write_calibration_files(truth, noise, o.seed, o.simulate_into);
    std::string out = "# truth of the simulated calibration files\n";
    const Vec3& l = truth.scanner_lever_arm_body;
    out += vec_line("scanner_lever_arm_m", l.x(), l.y(), l.z(), "{:.6f}");
    const MountingAngles& b = truth.scanner_boresight;
    out += vec_line("scanner_boresight_deg", rad_to_deg(b.roll), rad_to_deg(b.pitch), rad_to_deg(b.heading), "{:.6f}");
    const MountingAngles& m = truth.imu_mounting;
    out += vec_line("imu_mounting_deg", rad_to_deg(m.roll), rad_to_deg(m.pitch), rad_to_deg(m.heading), "{:.6f}");
    out += fmt::format("inclinometer_zero_deg = [{:.6f}, {:.6f}]\n", rad_to_deg(truth.inclinometer_zero_roll_rad),
                       rad_to_deg(truth.inclinometer_zero_pitch_rad));
    std::fputs(out.c_str(), stdout);
    return;
  }
  for (const auto& [name, value] : {std::pair{"--station-sigma-mm", o.station_sigma_mm}, {"--scanner-sigma-mm", o.scanner_sigma_mm},
                                    {"--body-sigma-mm", o.body_sigma_mm}, {"--ins-sigma-deg", o.ins_sigma_deg},
                                    {"--inclinometer-sigma-deg", o.inclinometer_sigma_deg}})
    if (!(value >= 0.0) || !std::isfinite(value)) throw InputError(fmt::format("tmls calibrate: {} must be >= 0", name));
  if (!(o.station_sigma_mm > 0.0) || !(o.inclinometer_sigma_deg > 0.0))
    throw InputError("tmls calibrate: --station-sigma-mm and --inclinometer-sigma-deg must be > 0");
  if (o.kind.empty() || o.file.empty())
    throw InputError("tmls calibrate: KIND (scanner, imu or inclinometer) and FILE are required");
  if (!fs::exists(o.file)) throw InputError(o.file, 0, "", "no such file");
  // Read the survey first: a bad --apply target fails before any work.
  std::optional<SurveyConfig> survey;
  if (!o.apply.empty()) survey = read_survey_config(o.apply, ctx.fb());

  std::optional<ScannerCalibration> scanner;
  std::optional<ImuCalibration> imu;
  std::optional<InclinometerCalibration> inclinometer;
  std::string out = fmt::format("# tmls calibrate {} {}  ([calibration] of survey.toml, docs/formats.md#survey-toml)\n", o.kind, o.file);
  if (o.kind == "scanner") {
    ScannerNoise noise{1e-3 * o.station_sigma_mm, 1e-3 * o.scanner_sigma_mm, 1e-3 * o.body_sigma_mm};
    scanner = calibrate_scanner(read_scanner_calibration_csv(o.file), noise, o.file, ctx.fb());
    out += print_scanner(*scanner);
  } else if (o.kind == "imu") {
    ImuNoise noise{1e-3 * o.station_sigma_mm, deg_to_rad(o.ins_sigma_deg), deg_to_rad(o.ins_sigma_deg)};
    imu = calibrate_imu(read_imu_calibration_csv(o.file, deg_to_rad(o.grid_convergence_deg)), noise, o.file, ctx.fb());
    out += print_imu(*imu);
  } else {
    InclinometerNoise noise{deg_to_rad(o.inclinometer_sigma_deg)};
    inclinometer = calibrate_inclinometer(read_inclinometer_calibration_csv(o.file), noise, o.file, ctx.fb());
    out += print_inclinometer(*inclinometer);
  }
  std::fputs(out.c_str(), stdout);
  std::fflush(stdout);
  if (survey) apply_to_survey(*survey, ctx, scanner, imu, inclinometer);
}

}  // namespace

void add_calibrate_command(CLI::App& app, Context& ctx) {
  auto opts = std::make_shared<CalibrateOptions>();
  auto* cmd = app.add_subcommand(
      "calibrate", "Scanner lever arm and boresight, IMU mounting or inclinometer zero from calibration files (docs/formats.md#calibration-files)");
  cmd->add_option("kind", opts->kind, "scanner, imu or inclinometer")
      ->check(CLI::IsMember({"scanner", "imu", "inclinometer"}));
  cmd->add_option("file", opts->file, "the calibration CSV file (docs/formats.md#calibration-files)");
  cmd->add_option("--apply", opts->apply, "write the values into this survey (folder or survey.toml); "
                                          "the previous file is kept as survey.toml.bak-<UTC time>");
  cmd->add_option("--station-sigma-mm", opts->station_sigma_mm, "total station, 1 sigma per axis")->capture_default_str();
  cmd->add_option("--scanner-sigma-mm", opts->scanner_sigma_mm, "reflector centres in the scan, 1 sigma per axis")
      ->capture_default_str();
  cmd->add_option("--body-sigma-mm", opts->body_sigma_mm, "trolley reflectors' body coordinates, 1 sigma per axis")
      ->capture_default_str();
  cmd->add_option("--ins-sigma-deg", opts->ins_sigma_deg, "INS heading, pitch and roll, 1 sigma")->capture_default_str();
  cmd->add_option("--inclinometer-sigma-deg", opts->inclinometer_sigma_deg, "one inclinometer reading, 1 sigma")
      ->capture_default_str();
  cmd->add_option("--grid-convergence-deg", opts->grid_convergence_deg,
                  "imu: subtracted from the INS heading when it is a true heading (docs/conventions.md)")
      ->capture_default_str();
  cmd->add_option("--simulate-into", opts->simulate_into)->group("");  // hidden: test data
  cmd->add_option("--seed", opts->seed)->group("");
  cmd->callback([opts, &ctx] {
    run(*opts, ctx);
    ctx.exit_code = 0;
  });
}

}  // namespace tmls::cli

#include "tmls/io/survey.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "io_test_util.hpp"
#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"

namespace tmls {
namespace {

using test::kSample40;
using test::RecordingFeedback;
using test::ScratchDir;
using test::write_text;
using ::testing::HasSubstr;

const char* kMinimalToml =
    "[files]\n"
    "imu = \"imu.csv\"\n"
    "odometer = \"odometer.csv\"\n"
    "scan = [\"scan.las\"]\n"
    "targets = \"targets.csv\"\n";

// survey.toml requires [calibration]; this one gives every key that is warned about.
const std::string kCalibration =
    "[calibration]\n"
    "scanner_lever_arm_m = [0, 0, 0.9]\n"
    "scanner_boresight_deg = [0, 0, 0]\n"
    "imu_mounting_deg = [0, 0, 0]\n";

TEST(SurveyConfig, ReadsSample40) {
  RecordingFeedback fb;
  const SurveyConfig c = read_survey_config(kSample40, fb);
  EXPECT_TRUE(fb.warnings.empty());
  EXPECT_EQ(c.survey.name, "sample40");
  EXPECT_EQ(c.survey.chainage_direction, 1);
  EXPECT_EQ(c.files.imu, fs::absolute(kSample40).lexically_normal() / "imu.csv");
  ASSERT_EQ(c.files.scan.size(), 1u);
  EXPECT_EQ(c.files.scan[0].filename(), "scan.las");
  EXPECT_TRUE(c.files.target_observations.empty());
  EXPECT_EQ(c.files.reference.filename(), "reference.csv");
  EXPECT_DOUBLE_EQ(c.calibration.scanner_lever_arm_body.y(), -0.02);
  EXPECT_DOUBLE_EQ(c.calibration.imu_mounting.roll, deg_to_rad(0.12));
  EXPECT_DOUBLE_EQ(c.calibration.imu_mounting.pitch, deg_to_rad(-0.08));
  EXPECT_DOUBLE_EQ(c.calibration.imu_mounting.heading, deg_to_rad(0.35));
  EXPECT_DOUBLE_EQ(c.calibration.inclinometer_zero_roll_rad, deg_to_rad(0.015));
  EXPECT_DOUBLE_EQ(c.sensors.heading_alignment_rad, deg_to_rad(0.09));
  EXPECT_DOUBLE_EQ(c.sensors.gyro_bias_rad_per_s, deg_to_rad(0.01) / 3600.0);
  EXPECT_DOUBLE_EQ(c.sensors.angle_random_walk_rad_per_sqrt_s, deg_to_rad(0.02) / 60.0);
  EXPECT_DOUBLE_EQ(c.targets.min_intensity, 50000.0);
  // The toml file itself is accepted as well as its folder.
  EXPECT_EQ(read_survey_config(kSample40 / "survey.toml").files.imu, c.files.imu);
}

TEST(SurveyConfig, WriteReadRoundTrip) {
  ScratchDir dir;
  SurveyConfig c;
  c.survey.name = "round \"trip\"";
  c.survey.crs = "EPSG:32650";
  c.survey.start_chainage_m = 12345.678;
  c.survey.chainage_direction = -1;
  c.survey.grid_convergence_rad = deg_to_rad(-0.731);
  c.survey.grid_scale_factor = 0.9996;
  c.files.imu = dir / "imu.csv";
  c.files.odometer = dir / "sub/odometer.csv";
  c.files.scan = {dir / "a.las", dir / "b.las"};
  c.files.targets = dir / "targets.csv";
  c.files.reference = dir / "reference.csv";
  c.calibration.scanner_lever_arm_body = Vec3(0.0512, -0.0198, 0.9497);
  c.calibration.scanner_boresight = {deg_to_rad(0.1), deg_to_rad(-0.2), deg_to_rad(0.3)};
  c.calibration.imu_mounting = {deg_to_rad(0.12), deg_to_rad(-0.08), deg_to_rad(0.35)};
  c.calibration.inclinometer_zero_roll_rad = deg_to_rad(0.015);
  c.calibration.inclinometer_zero_pitch_rad = deg_to_rad(-0.01);
  c.calibration.scanner_time_offset_s = -0.0125;
  c.calibration.odometer_lever_arm_body = Vec3(0.0, 0.75, 0.0);
  c.calibration.odometer_time_offset_s = 0.0375;
  c.sensors.odometer_scale = 0.0003;
  c.targets.diameter_m = 0.2;
  write_survey_config(c, dir / "survey.toml");
  const std::string text = test::read_text(dir / "survey.toml");
  EXPECT_THAT(text, HasSubstr("odometer = \"sub/odometer.csv\""));
  EXPECT_THAT(text, HasSubstr("scan = [\"a.las\", \"b.las\"]"));
  EXPECT_THAT(text, HasSubstr("imu_mounting_deg = [0.12, -0.08, 0.35]"));
  EXPECT_THAT(text, HasSubstr("inclinometer = \"\""));

  RecordingFeedback fb;
  const SurveyConfig r = read_survey_config(dir.path(), fb);
  EXPECT_TRUE(fb.warnings.empty());
  EXPECT_EQ(r.survey.name, c.survey.name);
  EXPECT_EQ(r.survey.crs, c.survey.crs);
  EXPECT_EQ(r.survey.crs_name, "WGS 84 / UTM zone 50N");  // PROJ's; no targets.csv: no factors to compare
  EXPECT_THAT(r.survey.crs_wkt, ::testing::StartsWith("PROJCS[\"WGS 84 / UTM zone 50N\""));
  EXPECT_DOUBLE_EQ(r.survey.start_chainage_m, c.survey.start_chainage_m);
  EXPECT_EQ(r.survey.chainage_direction, -1);
  EXPECT_NEAR(r.survey.grid_convergence_rad, c.survey.grid_convergence_rad, 1e-15);
  EXPECT_DOUBLE_EQ(r.survey.grid_scale_factor, 0.9996);
  EXPECT_EQ(r.files.odometer, c.files.odometer);
  EXPECT_EQ(r.files.scan, c.files.scan);
  EXPECT_TRUE(r.files.inclinometer.empty());
  EXPECT_EQ(r.files.reference, c.files.reference);
  EXPECT_TRUE((r.calibration.scanner_lever_arm_body - c.calibration.scanner_lever_arm_body).isZero(1e-15));
  EXPECT_NEAR(r.calibration.scanner_boresight.heading, c.calibration.scanner_boresight.heading, 1e-15);
  EXPECT_NEAR(r.calibration.imu_mounting.pitch, c.calibration.imu_mounting.pitch, 1e-15);
  EXPECT_NEAR(r.calibration.inclinometer_zero_pitch_rad, c.calibration.inclinometer_zero_pitch_rad, 1e-15);
  EXPECT_DOUBLE_EQ(r.calibration.scanner_time_offset_s, -0.0125);
  EXPECT_TRUE((r.calibration.odometer_lever_arm_body - Vec3(0.0, 0.75, 0.0)).isZero(1e-15));
  EXPECT_DOUBLE_EQ(r.calibration.odometer_time_offset_s, 0.0375);
  EXPECT_NEAR(r.sensors.gyro_bias_rad_per_s, c.sensors.gyro_bias_rad_per_s, 1e-20);
  EXPECT_NEAR(r.sensors.angle_random_walk_rad_per_sqrt_s, c.sensors.angle_random_walk_rad_per_sqrt_s, 1e-20);
  EXPECT_DOUBLE_EQ(r.sensors.odometer_scale, 0.0003);
  EXPECT_DOUBLE_EQ(r.targets.diameter_m, 0.2);
}

TEST(SurveyConfig, IntegersAcceptedForFloatsAndDefaults) {
  ScratchDir dir;
  write_text(dir / "survey.toml", std::string("[survey]\nstart_chainage_m = 100\ngrid_scale_factor = 1\n") +
                                       kMinimalToml + "[calibration]\nscanner_lever_arm_m = [0, 0, 1]\n");
  const SurveyConfig c = read_survey_config(dir.path());
  EXPECT_EQ(c.survey.start_chainage_m, 100.0);
  EXPECT_EQ(c.calibration.scanner_lever_arm_body, Vec3(0, 0, 1));
  EXPECT_EQ(c.survey.name, dir.path().filename().string());  // default: the folder name
  EXPECT_TRUE(c.files.inclinometer.empty());
  EXPECT_DOUBLE_EQ(c.sensors.control_point_m, 0.002);
}

TEST(SurveyConfig, WrongTypeNamesFileLineAndKey) {
  ScratchDir dir;
  write_text(dir / "survey.toml", std::string(kMinimalToml) + "\n[sensors]\nodometer_scale = \"small\"\n" + kCalibration);
  try {
    read_survey_config(dir.path());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 8u);
    EXPECT_THAT(e.what(), HasSubstr("survey.toml:8"));
    EXPECT_THAT(e.what(), HasSubstr("'sensors.odometer_scale'"));
    EXPECT_THAT(e.what(), HasSubstr("expected a number, found a string"));
  }
}

TEST(SurveyConfig, BadValuesAreErrors) {
  ScratchDir dir;
  auto expect_error = [&](const std::string& extra, const std::string& what) {
    const bool has_calibration = extra.find("[calibration]") != std::string::npos;
    write_text(dir / "survey.toml", kMinimalToml + extra + (has_calibration ? "" : kCalibration));
    EXPECT_INPUT_ERROR(read_survey_config(dir.path()), "survey.toml:", what);
  };
  expect_error("[calibration]\nscanner_lever_arm_m = [0, 1]\n", "expected an array of 3 numbers, found 2 elements");
  expect_error("[calibration]\nimu_mounting_deg = [0, \"a\", 1]\n", "element 2 is a string");
  expect_error("[calibration]\ninclinometer_zero_deg = 0.1\n", "expected an array of 2 numbers, found a float");
  expect_error("[survey]\nchainage_direction = 2\n", "expected 1 or -1");
  expect_error("[survey]\nchainage_direction = 1.0\n", "expected an integer, found a float");
  expect_error("[survey]\ngrid_scale_factor = 0\n", "out of range");
  expect_error("[survey]\ncrs = \"WGS84\"\n", "'survey.crs'");
  expect_error("[targets]\nmin_intensity = 70000\n", "out of range");
  expect_error("[survey\n", "TOML syntax");
  write_text(dir / "survey.toml", "[files]\nimu = \"imu.csv\"\nodometer = \"o.csv\"\nscan = [1]\ntargets = \"t.csv\"\n");
  EXPECT_INPUT_ERROR(read_survey_config(dir.path()), "survey.toml:4", "'files.scan'", "array of strings");
  write_text(dir / "survey.toml", "[files]\nimu = \"imu.csv\"\nscan = [\"a.las\"]\ntargets = \"t.csv\"\n");
  EXPECT_INPUT_ERROR(read_survey_config(dir.path()), "survey.toml:1", "'files.odometer' is missing");
  write_text(dir / "survey.toml", "[files]\nimu = \"\"\nodometer = \"o.csv\"\nscan = [\"a.las\"]\ntargets = \"t.csv\"\n");
  EXPECT_INPUT_ERROR(read_survey_config(dir.path()), "survey.toml:2", "'files.imu'", "required");
  write_text(dir / "survey.toml", "[files]\nimu = \"i\"\nodometer = \"o.csv\"\nscan = []\ntargets = \"t.csv\"\n");
  EXPECT_INPUT_ERROR(read_survey_config(dir.path()), "survey.toml:4", "at least one LAS file");
}

TEST(SurveyConfig, ImplausibleValuesAreErrors) {
  ScratchDir dir;
  auto expect_error = [&](const std::string& survey, const std::string& calibration, const std::string& what) {
    write_text(dir / "survey.toml", "[survey]\n" + survey + "\n" + kMinimalToml + "[calibration]\n" + calibration + "\n");
    EXPECT_INPUT_ERROR(read_survey_config(dir.path()), "survey.toml:", what);
  };
  expect_error("start_chainage_m = 1e20", "", "'survey.start_chainage_m': 1e+20 is out of range");
  expect_error("grid_scale_factor = 1.5", "", "'survey.grid_scale_factor'");
  expect_error("", "scanner_lever_arm_m = [0, 0, 1e6]", "z 1000000 m is out of the plausible range [-5, 5] m");
  expect_error("", "prism_lever_arm_m = [0, 900, 1]", "'calibration.prism_lever_arm_m': y 900 m");
  expect_error("", "imu_mounting_deg = [0, 0, 1e308]", "heading 1e+308 deg is out of the plausible range");
  expect_error("", "scanner_boresight_deg = [181, 0, 0]", "'calibration.scanner_boresight_deg': roll 181 deg");
  expect_error("", "inclinometer_zero_deg = [0, 12]", "pitch 12 deg");
  expect_error("", "scanner_time_offset_s = 1e300", "'calibration.scanner_time_offset_s'");
  write_text(dir / "survey.toml", std::string(kMinimalToml) + kCalibration + "[sensors]\ncontrol_point_m = 1000\n");
  EXPECT_INPUT_ERROR(read_survey_config(dir.path()), "survey.toml:", "'sensors.control_point_m'");
}

TEST(SurveyConfig, MissingCalibrationIsAnErrorMissingKeysAWarning) {
  ScratchDir dir;
  write_text(dir / "survey.toml", kMinimalToml);
  EXPECT_INPUT_ERROR(read_survey_config(dir.path()), "survey.toml", "section [calibration] is missing");
  write_text(dir / "survey.toml", std::string(kMinimalToml) + "[calibration]\nscanner_lever_arm_m = [0, 0, 1]\n");
  RecordingFeedback fb;
  read_survey_config(dir.path(), fb);
  ASSERT_EQ(fb.warnings.size(), 2u);
  EXPECT_THAT(fb.warnings[0], HasSubstr("key 'calibration.scanner_boresight_deg' is missing; zero assumed"));
}

TEST(SurveyConfig, ScanListedTwiceIsAnError) {
  ScratchDir dir;
  write_text(dir / "survey.toml", "[files]\nimu = \"i\"\nodometer = \"o\"\nscan = [\"a.las\", \"b.las\", \"./a.las\"]\n"
                                  "targets = \"t\"\n" + kCalibration);
  EXPECT_INPUT_ERROR(read_survey_config(dir.path()), "survey.toml:4", "'./a.las' is listed twice");
}

TEST(SurveyConfig, NonRegularFilesAreRefused) {
  EXPECT_INPUT_ERROR(read_survey_config("/dev/zero"), "/dev/zero", "not a regular file");
  EXPECT_INPUT_ERROR(read_imu_csv("/dev/zero", 0.0), "/dev/zero", "not a regular file");
  ScratchDir dir;
  fs::create_symlink("b.csv", dir / "a.csv");
  fs::create_symlink("a.csv", dir / "b.csv");
  EXPECT_INPUT_ERROR(read_odometer_csv(dir / "a.csv"), "a.csv", "symbolic link loop");
  EXPECT_INPUT_ERROR(read_odometer_csv(dir / (std::string(300, 'x') + ".csv")), "path too long");
}

TEST(SurveyConfig, MissingFileAndFolder) {
  ScratchDir dir;
  EXPECT_INPUT_ERROR(read_survey_config(dir.path()), "survey.toml", "not found");
  EXPECT_INPUT_ERROR(read_survey_config(dir / "nothing.toml"), "nothing.toml", "not found");
}

TEST(SurveyConfig, UnknownKeyIsAWarning) {
  ScratchDir dir;
  write_text(dir / "survey.toml",
             std::string(kMinimalToml) + "colour = \"red\"\n[sensors]\ngyro_bias = 1\n[extra]\n" + kCalibration);
  RecordingFeedback fb;
  const SurveyConfig c = read_survey_config(dir.path(), fb);
  ASSERT_EQ(fb.warnings.size(), 3u);
  EXPECT_THAT(fb.warnings[0], HasSubstr("survey.toml:6: unknown key 'files.colour'"));
  EXPECT_THAT(fb.warnings[1], HasSubstr("survey.toml:8: unknown key 'sensors.gyro_bias'"));
  EXPECT_THAT(fb.warnings[2], HasSubstr("survey.toml:9: unknown section or key 'extra'"));
}

TEST(SurveyConfig, AbsoluteAndParentPathsResolve) {
  ScratchDir dir;
  fs::create_directories(dir / "s");
  write_text(dir / "s/survey.toml", "[files]\nimu = \"../imu.csv\"\nodometer = \"" + (dir / "o.csv").string() +
                                        "\"\nscan = \"one.las\"\ntargets = \"./t.csv\"\n" + kCalibration);
  const SurveyConfig c = read_survey_config(dir / "s");
  EXPECT_EQ(c.files.imu, fs::absolute(dir / "imu.csv").lexically_normal());
  EXPECT_EQ(c.files.odometer, dir / "o.csv");
  ASSERT_EQ(c.files.scan.size(), 1u);  // a single string is accepted for scan
  EXPECT_EQ(c.files.targets, fs::absolute(dir / "s/t.csv").lexically_normal());
}

// --- CSV readers -----------------------------------------------------------------

TEST(SurveyCsv, ImuDegreesToRadiansAndConvergence) {
  ScratchDir dir;
  const auto path = write_text(dir / "imu.csv", "# INS\nroll_deg,time_s,pitch_deg,heading_deg,temp\n"
                                                "1,0.0,2,0.5,20\n-1,0.01,-2,359.5,20\n");
  const ImuSeries imu = read_imu_csv(path, deg_to_rad(1.0));
  ASSERT_EQ(imu.size(), 2u);
  EXPECT_DOUBLE_EQ(imu.time_s[1], 0.01);
  EXPECT_NEAR(imu.heading_rad(0), deg_to_rad(359.5), 1e-12);  // 0.5 - 1 wraps
  EXPECT_NEAR(imu.heading_rad(1), deg_to_rad(358.5), 1e-12);
  EXPECT_DOUBLE_EQ(imu.attitude_nav_imu(0).pitch, deg_to_rad(2.0));
  EXPECT_DOUBLE_EQ(imu.attitude_nav_imu(1).roll, deg_to_rad(-1.0));
}

TEST(SurveyCsv, ImuErrors) {
  ScratchDir dir;
  EXPECT_INPUT_ERROR(read_imu_csv(write_text(dir / "a.csv", "time_s,heading_deg,pitch_deg\n")), "a.csv:1",
                     "missing required column 'roll_deg'");
  EXPECT_INPUT_ERROR(read_imu_csv(write_text(dir / "b.csv", "time_s,heading_deg,pitch_deg,roll_deg\n")), "b.csv",
                     "no data rows");
  EXPECT_INPUT_ERROR(read_imu_csv(write_text(dir / "c.csv", "time_s,heading_deg,pitch_deg,roll_deg\n0,0,91,0\n")),
                     "c.csv:2", "pitch_deg", "outside [-90, 90]");
  EXPECT_INPUT_ERROR(
      read_imu_csv(write_text(dir / "d.csv", "time_s,heading_deg,pitch_deg,roll_deg\n0,0,0,0\n1,0,0,0\n0.5,0,0,0\n")),
      "d.csv:4", "time_s", "not after 1 at line 3");
  EXPECT_INPUT_ERROR(read_imu_csv(write_text(dir / "e.csv", "time_s,heading_deg,pitch_deg,roll_deg\n0,inf,0,0\n")),
                     "e.csv:2", "heading_deg", "finite");
}

TEST(SurveyCsv, OdometerAndInclinometer) {
  ScratchDir dir;
  const OdometerSeries odo = read_odometer_csv(write_text(dir / "o.csv", "distance_m,time_s\n0,0\n-0.5,0.01\n"));
  ASSERT_EQ(odo.size(), 2u);
  EXPECT_EQ(odo.distance_m[1], -0.5);
  EXPECT_EQ(odo.time_s[1], 0.01);
  const InclinometerSeries inc =
      read_inclinometer_csv(write_text(dir / "i.csv", "time_s,roll_deg,pitch_deg\n0,0.5,-0.25\n"));
  ASSERT_EQ(inc.size(), 1u);
  EXPECT_DOUBLE_EQ(inc.roll_rad[0], deg_to_rad(0.5));
  EXPECT_DOUBLE_EQ(inc.pitch_rad[0], deg_to_rad(-0.25));
  EXPECT_INPUT_ERROR(read_odometer_csv(write_text(dir / "p.csv", "time_s,distance_m\n0,0\n0,1\n")), "p.csv:3",
                     "not after 0 at line 2");
  EXPECT_INPUT_ERROR(read_odometer_csv(dir / "none.csv"), "none.csv", "not found");
}

// Rows "t,d" of an odometer file sampled at `rate_hz` moving at `speed` m/s.
std::string odometer_rows(double rate_hz, double seconds, double speed, double jump_at_s = -1.0) {
  std::string out = "time_s,distance_m\n";
  for (int k = 0; k <= static_cast<int>(seconds * rate_hz); ++k) {
    const double t = k / rate_hz;
    const double d = speed * t + (jump_at_s >= 0.0 && t >= jump_at_s ? 1.0 : 0.0);
    out += std::to_string(t) + "," + std::to_string(d) + "\n";
  }
  return out;
}

TEST(SurveyCsv, OdometerFasterThanATrolleyIsAnError) {
  ScratchDir dir;
  EXPECT_NO_THROW(read_odometer_csv(write_text(dir / "ok.csv", odometer_rows(100, 10, 1.5))));
  // Encoder ticks at 1 kHz are no speed: 1 mm in 1 ms, but 1.5 m/s over 0.1 s.
  EXPECT_NO_THROW(read_odometer_csv(write_text(dir / "ticks.csv", odometer_rows(1000, 2, 1.5))));
  EXPECT_INPUT_ERROR(read_odometer_csv(write_text(dir / "mm.csv", odometer_rows(100, 10, 1500))), "mm.csv:",
                     "distance_m", "faster than a trolley");
  EXPECT_INPUT_ERROR(read_odometer_csv(write_text(dir / "jump.csv", odometer_rows(100, 10, 1, 5.0))), "jump.csv:5",
                     "the distance changes by 1.");
  EXPECT_INPUT_ERROR(read_odometer_csv(write_text(dir / "neg.csv", odometer_rows(100, 10, -1))), "neg.csv",
                     "falls by 10", "negated");
  // Backing up for a while is normal.
  EXPECT_NO_THROW(read_odometer_csv(write_text(dir / "back.csv", "time_s,distance_m\n0,0\n1,1\n2,0.5\n3,1.5\n")));
}

TEST(SurveyCsv, AnglesOutOfRangeAreErrors) {
  ScratchDir dir;
  const std::string h = "time_s,heading_deg,pitch_deg,roll_deg\n";
  EXPECT_INPUT_ERROR(read_imu_csv(write_text(dir / "a.csv", h + "0,1e308,0,0\n")), "a.csv:2", "heading_deg",
                     "1e+308 deg is outside [-360, 360]");
  EXPECT_INPUT_ERROR(read_imu_csv(write_text(dir / "b.csv", h + "0,0,0,-181\n")), "b.csv:2", "roll_deg");
  EXPECT_NO_THROW(read_imu_csv(write_text(dir / "c.csv", h + "0,-179,0,179\n")));
  EXPECT_INPUT_ERROR(read_inclinometer_csv(write_text(dir / "i.csv", "time_s,roll_deg,pitch_deg\n0,91,0\n")),
                     "i.csv:2", "roll_deg");
}

TEST(SurveyCsv, TimeColumnsInMillisecondsOrNanosecondsAreErrors) {
  ScratchDir dir;
  const std::string h = "time_s,heading_deg,pitch_deg,roll_deg\n";
  std::string ms = h, ns = h;
  for (int k = 0; k < 50; ++k) {
    ms += std::to_string(5 * k) + ",0,0,0\n";                       // 200 Hz in ms
    ns += std::to_string(5000000LL * k + 1700000000000000000LL) + ",0,0,0\n";  // in ns
  }
  EXPECT_INPUT_ERROR(read_imu_csv(write_text(dir / "ms.csv", ms)), "ms.csv", "time_s", "milliseconds");
  EXPECT_INPUT_ERROR(read_imu_csv(write_text(dir / "ns.csv", ns)), "ns.csv", "time_s", "days");
}

TEST(SurveyCsv, TextThatIsNotUtf8AndOtherSeparatorsAreNamed) {
  ScratchDir dir;
  const std::string header = "id,east_m,north_m,height_m,role\n";
  EXPECT_INPUT_ERROR(read_targets_csv(write_text(dir / "a.csv", header + "C\xff" "1,1,2,3,control\n")), "a.csv:2", "id",
                     "'C\\xFF1' is not UTF-8");
  EXPECT_INPUT_ERROR(read_targets_csv(write_text(dir / "b.csv", header + "C\xc3\x28" "1,1,2,3,control\n")), "b.csv:2",
                     "not UTF-8");
  EXPECT_NO_THROW(read_targets_csv(write_text(dir / "c.csv", header + "K\xc3\xa4" "1,1,2,3,control\n")));  // Kä1
  EXPECT_INPUT_ERROR(read_odometer_csv(write_text(dir / "d.csv", "time_s;distance_m\n0;0\n")), "d.csv:1",
                     "this file seems to use ';' between fields");
}

TEST(SurveyCsv, TargetsRolesIdsAndSigma) {
  ScratchDir dir;
  const auto targets = read_targets_csv(write_text(
      dir / "t.csv", "id,role,east_m,north_m,height_m,sigma_m\nC1,control,1,2,3,0.001\nK1,check,4,5,6,\n"));
  ASSERT_EQ(targets.size(), 2u);
  EXPECT_EQ(targets[0].id, "C1");
  EXPECT_EQ(targets[0].role, TargetRole::Control);
  EXPECT_EQ(targets[0].position_nav, Vec3(1, 2, 3));
  EXPECT_EQ(targets[0].sigma_m, 0.001);
  EXPECT_EQ(targets[1].role, TargetRole::Check);
  EXPECT_TRUE(std::isnan(targets[1].sigma_m));
  EXPECT_STREQ(to_string(TargetRole::Check), "check");

  const std::string header = "id,east_m,north_m,height_m,role\n";
  EXPECT_INPUT_ERROR(read_targets_csv(write_text(dir / "a.csv", header + "C1,1,2,3,control\nC1,1,2,3,check\n")),
                     "a.csv:3", "'C1' already given at line 2");
  EXPECT_INPUT_ERROR(read_targets_csv(write_text(dir / "b.csv", header + "C1,1,2,3,used\n")), "b.csv:2", "role",
                     "expected 'control' or 'check'");
  EXPECT_INPUT_ERROR(read_targets_csv(write_text(dir / "c.csv", "id,east_m,north_m,height_m,role,sigma_m\nC1,1,2,3,check,-1\n")),
                     "c.csv:2", "sigma_m", "positive");
}

TEST(SurveyCsv, ObservationsFixesReference) {
  ScratchDir dir;
  const auto obs = read_target_observations_csv(
      write_text(dir / "o.csv", "id,time_s,x_m,y_m,z_m\nC1,1.5,0.001,-2,3\nC2,2.5,0,2,3\n"));
  ASSERT_EQ(obs.size(), 2u);
  EXPECT_EQ(obs[1].id, "C2");
  EXPECT_EQ(obs[0].position_scanner, Vec3(0.001, -2, 3));
  const auto fixes = read_position_fixes_csv(write_text(
      dir / "f.csv", "time_s,east_m,north_m,height_m,sigma_h_m,sigma_v_m\n10,500000.1,4400000.2,50.3,0.002,0.003\n"));
  ASSERT_EQ(fixes.size(), 1u);
  EXPECT_EQ(fixes[0].position_nav, Vec3(500000.1, 4400000.2, 50.3));
  EXPECT_EQ(fixes[0].sigma_v_m, 0.003);
  const Trajectory ref = read_reference_csv(
      write_text(dir / "r.csv", "time_s,east_m,north_m,height_m,heading_deg,pitch_deg,roll_deg\n1,2,3,4,90,1,-1\n"));
  ASSERT_EQ(ref.size(), 1u);
  EXPECT_FALSE(ref.has_chainage());
  EXPECT_DOUBLE_EQ(ref.attitude[0].heading, kPi / 2);
  EXPECT_EQ(ref.position_nav[0], Vec3(2, 3, 4));
}

TEST(SurveyData, ReadsSample40) {
  const SurveyConfig c = read_survey_config(kSample40);
  const SurveyData d = read_survey_data(c);
  EXPECT_EQ(d.imu.size(), 13225u);  // lines minus the header
  EXPECT_EQ(d.odometer.size(), 6613u);
  ASSERT_TRUE(d.inclinometer.has_value());
  EXPECT_EQ(d.inclinometer->size(), 3307u);
  EXPECT_EQ(d.targets.size(), 5u);
  ASSERT_TRUE(d.reference.has_value());
  EXPECT_EQ(d.reference->size(), 4813u);
  EXPECT_TRUE(d.target_observations.empty());
  EXPECT_NEAR(d.imu.heading_rad(0), deg_to_rad(10.292274), 1e-12);
}

TEST(SurveyData, InclinometerOptionalAndConvergenceApplied) {
  ScratchDir dir;
  write_text(dir / "survey.toml", std::string("[survey]\ngrid_convergence_deg = 0.5\n") + kMinimalToml + kCalibration);
  write_text(dir / "imu.csv", "time_s,heading_deg,pitch_deg,roll_deg\n0,10,0,0\n");
  write_text(dir / "odometer.csv", "time_s,distance_m\n0,0\n");
  write_text(dir / "targets.csv", "id,east_m,north_m,height_m,role\nA,1,2,3,control\n");
  const SurveyData d = read_survey_data(read_survey_config(dir.path()));
  EXPECT_FALSE(d.inclinometer.has_value());
  EXPECT_FALSE(d.reference.has_value());
  EXPECT_NEAR(d.imu.heading_rad(0), deg_to_rad(9.5), 1e-12);
  fs::remove(dir / "odometer.csv");
  EXPECT_INPUT_ERROR(read_survey_data(read_survey_config(dir.path())), "odometer.csv", "not found");
}

TEST(SurveyData, FilesOfOneSurveyShareATimeBase) {
  ScratchDir dir;
  write_text(dir / "survey.toml", std::string(kMinimalToml) + kCalibration);
  std::string imu = "time_s,heading_deg,pitch_deg,roll_deg\n";
  for (int k = 0; k <= 1000; ++k) imu += std::to_string(0.01 * k) + ",0,0,0\n";
  write_text(dir / "imu.csv", imu);
  write_text(dir / "targets.csv", "id,east_m,north_m,height_m,role\nA,1,2,3,control\n");
  write_text(dir / "odometer.csv", "time_s,distance_m\n0,0\n5,1\n10,2\n");
  EXPECT_NO_THROW(read_survey_data(read_survey_config(dir.path())));
  write_text(dir / "odometer.csv", "time_s,distance_m\n0,0\n5000,1\n10000,2\n");  // ms
  EXPECT_INPUT_ERROR(read_survey_data(read_survey_config(dir.path())), "odometer.csv", "hardly overlap", "imu.csv");
}

}  // namespace
}  // namespace tmls

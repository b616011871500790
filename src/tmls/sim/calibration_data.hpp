#pragma once
// Simulated calibration measurements: the three SPEC 5 files made
// from true calibration values plus measurement noise, so that the whole chain can be
// run from calibration to point cloud, and so that tests/calib can check the
// calibration against known truth.
//
//   void write_calibration_files(const CalibrationTruth&, const CalibrationNoise&,
//                                unsigned seed, const std::filesystem::path& folder);
//
// writes folder/calibration_scanner.csv, folder/calibration_imu.csv and
// folder/calibration_inclinometer.csv (atomically; the folder must exist). The same
// truth, noise and seed give the same files. The method and the scene are described in
// docs/calibration.md.
#include <filesystem>
#include <string>
#include <vector>

#include "tmls/core/angles.hpp"
#include "tmls/core/rotation.hpp"

namespace tmls::sim {

// The scene of the calibration: where reflectors, prisms and setups are. Defaults are
// a typical metro trolley (reflector frame +-0.6 m) in a 5.5 m tunnel.
struct CalibrationScene {
  // Scanner calibration (SPEC 5 `scanner`).
  int wall_reflectors = 6;                  // on the tunnel wall around the trolley
  double tunnel_radius_m = 2.75;
  double tunnel_axis_height_m = 1.75;       // above the track centre
  double wall_reflector_spread_m = 1.5;     // they are at -spread, 0, +spread along the track
  int trolley_reflectors = 4;               // on the trolley frame, body coordinates known
  double trolley_reflector_half_length_m = 0.6;
  double trolley_reflector_half_width_m = 0.45;
  // IMU mounting (SPEC 5 `imu`): prisms A (front), B (rear) at +-half_length on the
  // long axis, C on the left level with their midpoint, all prism_height_m above b.
  int imu_setups = 4;                       // the trolley turned round between setups
  double prism_half_length_m = 0.6;
  double prism_left_offset_m = 0.75;
  double prism_height_m = 0.3;
  double ins_heading_offset_rad = 0.0;      // INS heading = grid heading + this (grid convergence)
  // Inclinometer zero (SPEC 5 `inclinometer`).
  int inclinometer_readings_per_face = 5;
  double spot_roll_rad = deg_to_rad(1.1);   // tilt of the spot, facing forward (a cant of 29 mm)
  double spot_pitch_rad = deg_to_rad(0.25);
};

// True values, SI units (what the sensors obey). sim::CalibrationSetup (simulator.hpp)
// repeats these defaults; `tmls simulate` passes its scenario's values.
struct CalibrationTruth {
  Vec3 scanner_lever_arm_body = Vec3(0.0512, -0.0198, 0.9497);  // scanner origin in b
  MountingAngles scanner_boresight{0.0021, -0.0061, 0.0140};    // s in b (0.12, -0.35, 0.80 deg)
  MountingAngles imu_mounting{0.0021, -0.0014, 0.0061};         // i in b (0.12, -0.08, 0.35 deg)
  double inclinometer_zero_roll_rad = 0.00026;                  // reading = true + zero (0.015 deg)
  double inclinometer_zero_pitch_rad = -0.00017;                // -0.01 deg
  CalibrationScene scene;
};

// 1 sigma of the measurements, SI units.
struct CalibrationNoise {
  double station_m = 0.001;                  // total station, per coordinate axis
  double scanner_m = 0.0005;                 // reflector centres from the static scan, per axis
  double body_m = 0.0;                       // trolley reflectors' body coordinates (design values)
  double ins_rad = deg_to_rad(0.005);           // INS heading, pitch, roll
  double inclinometer_rad = deg_to_rad(0.005);  // one reading, per axis
};

// The measurements in memory (for tests), in the units of SPEC 5 turned to SI.
struct SimScannerRow {
  std::string id;
  std::string frame;  // station, scanner or body
  Vec3 p_m;
};
struct SimImuRow {
  std::string setup;
  Vec3 a_nav, b_nav, c_nav;
  Attitude attitude_nav_imu;  // as the INS reports it (heading includes ins_heading_offset_rad)
};
struct SimInclinometerRow {
  bool forward = true;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
};
struct CalibrationData {
  std::vector<SimScannerRow> scanner;
  std::vector<SimImuRow> imu;
  std::vector<SimInclinometerRow> inclinometer;
};

CalibrationData simulate_calibration_data(const CalibrationTruth& truth, const CalibrationNoise& noise, unsigned seed);

// SPEC 5 CSV text of each file.
std::string format_scanner_calibration_csv(const CalibrationData& data, unsigned seed);
std::string format_imu_calibration_csv(const CalibrationData& data, unsigned seed);
std::string format_inclinometer_calibration_csv(const CalibrationData& data, unsigned seed);

void write_calibration_files(const CalibrationTruth& truth, const CalibrationNoise& noise, unsigned seed,
                             const std::filesystem::path& folder);

}  // namespace tmls::sim

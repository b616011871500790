// libFuzzer harness: the calibration files (SPEC 5) and the calibrations computed from
// them. The first byte picks the kind, the rest is the file.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fuzz_input.hpp"
#include "tmls/calib/calibration_files.hpp"
#include "tmls/calib/imu_mounting.hpp"
#include "tmls/calib/inclinometer_zero.hpp"
#include "tmls/calib/scanner_calibration.hpp"
#include "tmls/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t pick = data[0] % 3;
  const auto path = tmls::fuzz::write_input("calibration.csv", data + 1, size - 1);
  using namespace tmls::calib;
  try {
    if (pick == 0) {
      const auto points = read_scanner_calibration_csv(path);
      (void)calibrate_scanner(points, ScannerNoise{}, path.string());
    } else if (pick == 1) {
      const auto setups = read_imu_calibration_csv(path, 0.0);
      (void)calibrate_imu(setups, ImuNoise{}, path.string());
    } else {
      const auto readings = read_inclinometer_calibration_csv(path);
      const InclinometerCalibration c = calibrate_inclinometer(readings, InclinometerNoise{}, path.string());
      // What --apply would write must be a finite angle.
      if (!std::isfinite(c.zero_roll_rad) || !std::isfinite(c.zero_pitch_rad)) std::abort();
    }
  } catch (const tmls::InputError&) {
  }
  return 0;
}

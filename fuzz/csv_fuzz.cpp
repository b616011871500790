// libFuzzer harness: the survey CSV readers (SPEC 2). The first byte picks the reader,
// the rest is the file. Bad input must end in tmls::InputError; anything else (a
// crash, another exception, a sanitizer report, a leak) is a finding.
#include <cstddef>
#include <cstdint>

#include "fuzz_input.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/csv.hpp"
#include "tmls/io/survey.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t pick = data[0] % 8;
  const auto path = tmls::fuzz::write_input("input.csv", data + 1, size - 1);
  try {
    switch (pick) {
      case 0: tmls::read_imu_csv(path, 0.01); break;
      case 1: tmls::read_odometer_csv(path); break;
      case 2: tmls::read_inclinometer_csv(path); break;
      case 3: tmls::read_targets_csv(path); break;
      case 4: tmls::read_target_observations_csv(path); break;
      case 5: tmls::read_position_fixes_csv(path); break;
      case 6: tmls::read_reference_csv(path); break;
      default: {  // the generic reader: every accessor on every row
        tmls::CsvReader csv(path, {"time_s", "id"}, {"x_m"});
        while (csv.next()) {
          (void)csv.text(1);
          if (!csv.is_empty(2)) (void)csv.number(2);
          (void)csv.number_in(0, -1e9, 1e9, "s");
        }
      }
    }
  } catch (const tmls::InputError&) {
  }
  return 0;
}

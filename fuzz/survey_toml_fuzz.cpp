// libFuzzer harness: survey.toml (SPEC 2). What the reader accepts, the writer writes
// and the reader accepts again with the same values (write-read round trip).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fuzz_input.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/survey.hpp"

namespace {
void require(bool ok) {
  if (!ok) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = tmls::fuzz::write_input("survey.toml", data, size);
  tmls::SurveyConfig config;
  try {
    config = tmls::read_survey_config(path);
  } catch (const tmls::InputError&) {
    return 0;
  }
  const auto again_path = tmls::fuzz::scratch_dir() / "again.toml";
  tmls::write_survey_config(config, again_path);
  const tmls::SurveyConfig again = tmls::read_survey_config(again_path);  // must not throw
  require(again.files.scan.size() == config.files.scan.size());
  require(again.survey.chainage_direction == config.survey.chainage_direction);
  require(std::fabs(again.survey.start_chainage_m - config.survey.start_chainage_m) <=
          1e-9 * std::fabs(config.survey.start_chainage_m) + 1e-12);
  require((again.calibration.scanner_lever_arm_body - config.calibration.scanner_lever_arm_body).norm() < 1e-9);
  return 0;
}

#include "tmls/io/scan_time_base.hpp"

#include <fmt/format.h>

#include <cmath>

namespace tmls {

TimeBase classify_time(double t_s) {
  if (t_s >= 0.0 && t_s <= kGpsWeekS) return TimeBase::GpsWeek;
  if (t_s > 1e8 && t_s < 1e9) return TimeBase::AdjustedStandard;
  if (t_s >= 1e9 && t_s < 2e9) return TimeBase::StandardGps;
  return TimeBase::Other;
}

const char* to_string(TimeBase base) {
  switch (base) {
    case TimeBase::GpsWeek: return "GPS week seconds";
    case TimeBase::AdjustedStandard: return "adjusted standard GPS time";
    case TimeBase::StandardGps: return "standard GPS seconds";
    case TimeBase::Other: return "neither GPS week nor standard GPS time";
  }
  return "";
}

std::string scan_time_mismatch_cause(double scan_first_s, double scan_last_s, double ins_first_s,
                                     double ins_last_s, double offset_s, bool scan_adjusted_standard) {
  const TimeBase scan = classify_time(0.5 * (scan_first_s + scan_last_s));
  const TimeBase ins = classify_time(0.5 * (ins_first_s + ins_last_s));
  const char* declared = scan_adjusted_standard ? "adjusted standard GPS time (global encoding bit 0 set)"
                                                : "GPS week time (global encoding bit 0 clear)";
  std::string out;
  if (scan_adjusted_standard && scan == TimeBase::GpsWeek) {
    out = fmt::format("the scan header declares {} but its times look like GPS week seconds; ", declared);
  } else if (!scan_adjusted_standard && scan == TimeBase::AdjustedStandard) {
    out = fmt::format("the scan header declares {} but its times look like adjusted standard GPS time; ", declared);
  }
  // The offset that puts the scan's start on the INS's, and the one made of whole
  // GPS weeks (week seconds against a continuous GPS time): with shift s = 1e9 for
  // adjusted standard time (t + s = GPS seconds), else 0, survey = scan + offset with
  // offset = W weeks + s_scan - s_ins.
  const double needed = ins_first_s - scan_first_s;
  auto shift = [](TimeBase b) { return b == TimeBase::AdjustedStandard ? 1e9 : 0.0; };
  const double weeks = std::round((ins_first_s + shift(ins) - scan_first_s - shift(scan)) / kGpsWeekS);
  const double week_offset = weeks * kGpsWeekS + shift(scan) - shift(ins);
  const bool week_fits = weeks != 0.0 && scan_first_s + week_offset <= ins_last_s &&
                         scan_last_s + week_offset >= ins_first_s;
  auto continuous = [](TimeBase b) { return b == TimeBase::AdjustedStandard || b == TimeBase::StandardGps; };
  const bool week_against_continuous =
      (scan == TimeBase::GpsWeek && continuous(ins)) || (ins == TimeBase::GpsWeek && continuous(scan));
  if (week_against_continuous && week_fits) {
    out += fmt::format("likely cause: the scan's times are {} and the INS's are {}; they line up with "
                       "scanner_time_offset_s = {:.0f} ({:.0f} weeks{})",
                       to_string(scan), to_string(ins), week_offset, weeks,
                       ins == TimeBase::AdjustedStandard || scan == TimeBase::AdjustedStandard
                           ? ", adjusted standard GPS time being GPS seconds - 1e9"
                           : "");
  } else if (scan != ins) {
    out += fmt::format("likely cause: the scan's times are {} and the INS's are {}: export both in one time "
                       "base, or set scanner_time_offset_s ({:.3f} s would put the scan's start on the INS's)",
                       to_string(scan), to_string(ins), needed);
  } else if (offset_s == 0.0) {
    out += fmt::format("likely cause: a missing scanner_time_offset_s (it is 0; {:.3f} s would put the scan's "
                       "start on the INS's)",
                       needed);
  } else {
    out += fmt::format("likely cause: a wrong scanner_time_offset_s ({} s; {:.3f} s would put the scan's start "
                       "on the INS's)",
                       offset_s, needed);
  }
  return out;
}

}  // namespace tmls

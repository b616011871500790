#pragma once
// Which time base a scan's GPS times are in, and why a scan's times may miss the
// INS's (docs/formats.md#scan-files). LAS GPS time is either GPS week time (seconds
// since the start of the GPS week, 0 to 604800; LAS 1.0 and 1.1 always, later ones
// when global encoding bit 0 is clear) or adjusted standard GPS time (GPS seconds
// since 1980-01-06 minus 1e9; bit 0 set). The survey's time base is the INS's;
// scanner time + scanner_time_offset_s = survey time (SPEC 2).
#include <string>

namespace tmls {

constexpr double kGpsWeekS = 604800.0;

enum class TimeBase { GpsWeek, AdjustedStandard, StandardGps, Other };

// What a time looks like by its size: [0, 1 week] week seconds; (1e8, 1e9) adjusted
// standard GPS time (1983 to 2011 + 1e9 s, i.e. the years 2012 to 2040 after the
// -1e9 adjustment and some margin either side); [1e9, 2e9) unadjusted standard GPS
// seconds; anything else (a receiver's own clock, seconds since power-on) Other.
TimeBase classify_time(double t_s);
const char* to_string(TimeBase base);

// The likely cause, in one sentence, of scan times [scan_first_s, scan_last_s]
// (scanner time) missing the INS span [ins_first_s, ins_last_s] (survey time) with
// the given scanner_time_offset_s; `scan_adjusted_standard` is the scan header's
// global encoding bit 0. Names a scanner_time_offset_s that would line them up when
// the two differ by whole GPS weeks or the offset looks missing.
std::string scan_time_mismatch_cause(double scan_first_s, double scan_last_s, double ins_first_s,
                                     double ins_last_s, double offset_s, bool scan_adjusted_standard);

}  // namespace tmls

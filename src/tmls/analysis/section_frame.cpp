#include "tmls/analysis/section_frame.hpp"

#include <algorithm>
#include <cmath>

namespace tmls::analysis {

Vec2 SectionFrame::track_to_section(const Vec2& track) const {
  const double c = std::cos(roll_rad), s = std::sin(roll_rad);
  return {c * track.x() - s * track.y(), s * track.x() + c * track.y()};
}

Vec2 SectionFrame::section_to_track(const Vec2& section) const {
  const double c = std::cos(roll_rad), s = std::sin(roll_rad);
  return {c * section.x() + s * section.y(), -s * section.x() + c * section.y()};
}

ChainageSpan chainage_span(const Trajectory& trajectory) {
  ChainageSpan span{0.0, -1.0};
  if (!trajectory.has_chainage() || trajectory.empty()) return span;
  const auto [lo, hi] = std::minmax_element(trajectory.chainage_m.begin(), trajectory.chainage_m.end());
  return {*lo, *hi};
}

std::optional<SectionFrame> section_frame_at(const Trajectory& trajectory, double chainage_m) {
  if (!trajectory.has_chainage() || trajectory.size() < 2) return std::nullopt;
  const auto& ch = trajectory.chainage_m;
  for (std::size_t i = 0; i + 1 < ch.size(); ++i) {
    const double a = ch[i], b = ch[i + 1];
    if ((chainage_m - a) * (chainage_m - b) > 0.0 || a == b) continue;
    const double f = (chainage_m - a) / (b - a);
    const double t = trajectory.time_s[i] + f * (trajectory.time_s[i + 1] - trajectory.time_s[i]);
    const Pose pose = interpolate_pose(trajectory, t);
    SectionFrame frame;
    frame.chainage_m = chainage_m;
    frame.time_s = t;
    frame.origin_nav = pose.position_nav;
    frame.heading_rad = pose.attitude.heading;
    frame.pitch_rad = pose.attitude.pitch;
    frame.roll_rad = pose.attitude.roll;
    // Heading is clockwise from North: forward = (sin, cos, 0) (SPEC 1); left = up x forward.
    frame.along_nav = Vec3(std::sin(frame.heading_rad), std::cos(frame.heading_rad), 0.0);
    frame.across_nav = Vec3(-std::cos(frame.heading_rad), std::sin(frame.heading_rad), 0.0);
    return frame;
  }
  return std::nullopt;
}

std::vector<double> chainages_every(const ChainageSpan& span, double step_m) {
  std::vector<double> out;
  if (!(step_m > 0.0) || span.max_m < span.min_m) return out;
  const long first = static_cast<long>(std::ceil(span.min_m / step_m - 1e-9));
  const long last = static_cast<long>(std::floor(span.max_m / step_m + 1e-9));
  for (long k = first; k <= last; ++k) {
    const double c = static_cast<double>(k) * step_m;
    if (span.contains(c)) out.push_back(c);
  }
  return out;
}

}  // namespace tmls::analysis

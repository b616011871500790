#pragma once
// A realistic output folder of `tmls process` (docs/architecture.md, "Output
// folder"), written without the pipeline so that the report can be developed and
// tested on its own: a 260 m tunnel with a curve, dead reckoning that drifts as in
// Han 2022 Table 4, a corrected trajectory within a few mm, controls, a rejected
// control, check targets, a target not found, the diagnostics, and LAS tiles of a
// circular lining with ring joints and bright targets.
#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tmls/core/angles.hpp"
#include "tmls/core/chainage.hpp"
#include "tmls/io/las.hpp"

namespace tmls::report::fixture {

// The whole file as bytes.
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// An empty folder TMLS_BINARY_DIR/folder/name for one test.
inline std::filesystem::path fresh_dir(const std::string& folder, const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(TMLS_BINARY_DIR) / folder / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

struct FixtureOptions {
  double length_m = 260.0;
  double speed_m_s = 1.0;
  double static_s = 12.0;            // standing still at each end
  bool reference = true;             // write deviations.csv and the reference figures
  bool cloud = true;
  double profile_spacing_m = 0.10;   // along the tunnel
  int points_per_profile = 360;      // round the tunnel
  double tile_length_m = 50.0;
  double check_error_m = 0.004;      // horizontal error of the check targets
  std::uint64_t seed = 7;
};

struct FixturePose {
  double t, c, e, n, h, heading_deg, pitch_deg, roll_deg;
};

struct FixtureTarget {
  std::string id, role, status;
  double chainage_m, angle_deg;      // angle: unrolled (0 crown, +90 left wall)
  double e = 0, n = 0, h = 0;        // surveyed centre
  double de = 0, dn = 0, dh = 0;     // found - surveyed
};

inline constexpr double kTunnelRadius = 2.75;
inline constexpr double kAxisHeight = 1.9;   // tunnel axis above top of rail
inline constexpr double kE0 = 500123.0, kN0 = 3000456.0, kH0 = 45.0;

// Alignment: straight, a curve to the right of radius 400 m, straight. Returns the
// pose of the track centre at chainage c (heading in degrees).
inline FixturePose fixture_pose_at(double c) {
  const double h0 = deg_to_rad(30.0);
  const double c1 = 80.0, c2 = 180.0, radius = 400.0;
  double heading = h0, e = 0.0, n = 0.0;
  auto advance = [&](double len, double curvature) {
    if (curvature == 0.0) {
      e += len * std::sin(heading);
      n += len * std::cos(heading);
    } else {
      const double dh = len * curvature;
      // Exact arc: heading turns by dh (clockwise positive = to the right).
      e += (std::cos(heading) - std::cos(heading + dh)) / curvature;
      n += (std::sin(heading + dh) - std::sin(heading)) / curvature;
      heading += dh;
    }
  };
  advance(std::min(c, c1), 0.0);
  if (c > c1) advance(std::min(c, c2) - c1, 1.0 / radius);
  if (c > c2) advance(c - c2, 0.0);
  FixturePose p{};
  p.c = c;
  p.e = kE0 + e;
  p.n = kN0 + n;
  p.h = kH0 + 0.003 * c;  // 3 per mille up
  p.heading_deg = rad_to_deg(wrap_two_pi(heading));
  p.pitch_deg = rad_to_deg(std::atan(0.003));
  p.roll_deg = (c > c1 && c < c2) ? rad_to_deg(std::asin(0.06 / 1.5)) : 0.0;  // cant on the curve
  return p;
}

// Dead-reckoning drift at chainage c, growing with distance (Han 2022 Table 4).
inline void fixture_drift(double c, double* lateral_m, double* vertical_m) {
  const double s = c / 260.0;
  *lateral_m = 0.035 - 0.45 * s * s + 0.23 * s * s * s;
  *vertical_m = 0.03 - 0.40 * s * s;
}

inline std::vector<FixtureTarget> fixture_targets(const FixtureOptions& o) {
  const double L = o.length_m;
  std::vector<FixtureTarget> t = {
      {"T1", "control", "used", 0.04 * L, 70.0},   {"T2", "control", "used", 0.30 * L, -70.0},
      {"C1", "check", "check", 0.45 * L, 65.0},    {"T3", "control", "rejected", 0.55 * L, 75.0},
      {"T4", "control", "used", 0.70 * L, -65.0},  {"C2", "check", "check", 0.82 * L, -75.0},
      {"T5", "control", "used", 0.96 * L, 70.0},   {"C3", "check", "not_found", 0.62 * L, 40.0},
  };
  for (auto& x : t) {
    const FixturePose p = fixture_pose_at(x.chainage_m);
    const double a = deg_to_rad(x.angle_deg);
    const double left = kTunnelRadius * std::sin(a), up = kAxisHeight + kTunnelRadius * std::cos(a);
    const double hd = deg_to_rad(p.heading_deg);
    x.e = p.e - left * std::cos(hd);
    x.n = p.n + left * std::sin(hd);
    x.h = p.h + up;
    if (x.status == "used") {
      x.de = 0.0012;
      x.dn = -0.0008;
      x.dh = 0.0005;
    } else if (x.status == "check") {
      x.de = o.check_error_m * 0.6;
      x.dn = o.check_error_m * 0.8;
      x.dh = -0.0021;
    } else if (x.status == "rejected") {
      x.de = 0.031;
      x.dn = -0.054;
      x.dh = 0.012;
    }
  }
  return t;
}

inline void fixture_write(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

// Writes the whole folder; returns the report.json it wrote.
inline nlohmann::json write_fixture_output(const std::filesystem::path& dir, const FixtureOptions& o = {}) {
  namespace fs = std::filesystem;
  fs::create_directories(dir / "diagnostics");
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double run_s = o.length_m / o.speed_m_s;
  const double total_s = run_s + 2 * o.static_s;
  const double t0 = 1000.0;
  auto chainage_at_time = [&](double t) {
    const double tr = t - t0 - o.static_s;
    return std::clamp(tr, 0.0, run_s) * o.speed_m_s;
  };

  // trajectory.csv, dead_reckoning.csv, deviations.csv at 10 Hz; roll.csv.
  std::string traj = "time_s,chainage_m,east_m,north_m,height_m,heading_deg,pitch_deg,roll_deg,sigma_east_m,sigma_north_m,sigma_height_m\n";
  std::string dr = "time_s,chainage_m,east_m,north_m,height_m,heading_deg,pitch_deg,roll_deg\n";
  std::string dev = "time_s,chainage_m,lateral_before_m,vertical_before_m,along_before_m,lateral_m,vertical_m,along_m\n";
  std::string roll = "time_s,imu_roll_deg,inclinometer_roll_deg,corrected_roll_deg,static\n";
  std::string states = "time_s,chainage_m,heading_error_deg,sigma_heading_error_deg,odometer_scale,sigma_odometer_scale,gyro_z_bias_deg_per_h,sigma_gyro_z_bias_deg_per_h\n";
  double lat_b_sum = 0, ver_b_sum = 0, lat_sum = 0, ver_sum = 0, lat_b_max = 0, ver_b_max = 0, lat_max = 0, ver_max = 0;
  int count = 0;
  nlohmann::json table = nlohmann::json::array();
  double next_table = 5.0;
  for (int k = 0; k <= static_cast<int>(total_s * 10); ++k) {
    const double t = t0 + k * 0.1;
    const double c = chainage_at_time(t);
    const FixturePose p = fixture_pose_at(c);
    const double lat = 0.004 * std::sin(c / 23.0) + 0.0006 * gauss(rng);
    const double ver = 0.003 * std::cos(c / 31.0) + 0.0005 * gauss(rng);
    double lat_b = 0, ver_b = 0;
    fixture_drift(c, &lat_b, &ver_b);
    const double hd = deg_to_rad(p.heading_deg);
    const double sig = 0.0015 + 0.002 * std::fabs(std::sin(c / 40.0));
    traj += fmt::format("{:.3f},{:.4f},{:.4f},{:.4f},{:.4f},{:.5f},{:.5f},{:.5f},{:.4f},{:.4f},{:.4f}\n", t, c,
                        p.e - lat * std::cos(hd), p.n + lat * std::sin(hd), p.h + ver, p.heading_deg, p.pitch_deg, p.roll_deg, sig,
                        sig, 0.8 * sig);
    dr += fmt::format("{:.3f},{:.4f},{:.4f},{:.4f},{:.4f},{:.5f},{:.5f},{:.5f}\n", t, c * 1.0004, p.e - lat_b * std::cos(hd),
                      p.n + lat_b * std::sin(hd), p.h + ver_b, p.heading_deg, p.pitch_deg, p.roll_deg);
    dev += fmt::format("{:.3f},{:.4f},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f}\n", t, c, lat_b, ver_b, 0.0004 * c, lat, ver,
                       0.0005 * gauss(rng));
    const bool still = (t - t0) < o.static_s || (t - t0) > o.static_s + run_s;
    const double imu_roll = p.roll_deg + 0.02 + 0.00015 * (t - t0) + 0.004 * gauss(rng);
    const double inc_roll = p.roll_deg + (still ? 0.003 * gauss(rng) : 0.08 * gauss(rng));
    roll += fmt::format("{:.3f},{:.5f},{:.5f},{:.5f},{}\n", t, imu_roll, inc_roll, p.roll_deg + 0.002 * gauss(rng), still ? 1 : 0);
    if (k % 5 == 0) {
      const double s_h = 0.004 + 0.01 * std::fabs(std::sin(c / 60.0 * kPi));
      states += fmt::format("{:.3f},{:.4f},{:.5f},{:.5f},{:.7f},{:.7f},{:.4f},{:.4f}\n", t, c, 0.01 * std::sin(c / 90.0), s_h,
                            0.00038 + 0.00002 * std::sin(c / 50.0), 0.00004 + 0.00003 * std::exp(-c / 60.0),
                            0.008 + 0.002 * std::cos(c / 70.0), 0.003 + 0.002 * std::exp(-c / 80.0));
    }
    if (!still || (t - t0) > o.static_s) {
      lat_b_sum += std::fabs(lat_b);
      ver_b_sum += std::fabs(ver_b);
      lat_sum += std::fabs(lat);
      ver_sum += std::fabs(ver);
      lat_b_max = std::max(lat_b_max, std::fabs(lat_b));
      ver_b_max = std::max(ver_b_max, std::fabs(ver_b));
      lat_max = std::max(lat_max, std::fabs(lat));
      ver_max = std::max(ver_max, std::fabs(ver));
      ++count;
    }
    if (c >= next_table && c < o.length_m) {
      table.push_back({{"chainage_m", c}, {"time_s", t}, {"lateral_before_m", lat_b}, {"vertical_before_m", ver_b},
                       {"lateral_m", lat}, {"vertical_m", ver}, {"along_m", 0.0}, {"along_before_m", 0.0004 * c}});
      next_table += 25.0;
    }
  }
  fixture_write(dir / "trajectory.csv", traj);
  fixture_write(dir / "diagnostics/dead_reckoning.csv", dr);
  if (o.reference) fixture_write(dir / "diagnostics/deviations.csv", dev);
  fixture_write(dir / "diagnostics/roll.csv", roll);
  fixture_write(dir / "diagnostics/error_states.csv", states);

  // attitude_smoothing.csv: 20 s of motion at 200 Hz with jitter.
  std::string att = "time_s,heading_raw_deg,heading_smoothed_deg,pitch_raw_deg,pitch_smoothed_deg,roll_raw_deg,roll_smoothed_deg\n";
  const double ts0 = t0 + o.static_s + 40.0;
  for (int k = 0; k < 4000; ++k) {
    const double t = ts0 + k * 0.005;
    const FixturePose p = fixture_pose_at(chainage_at_time(t));
    const double jitter = std::sin(2 * kPi * 7.0 * t);
    att += fmt::format("{:.3f},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f}\n", t, p.heading_deg + 0.01 * jitter + 0.003 * gauss(rng),
                       p.heading_deg, p.pitch_deg + 0.008 * jitter + 0.002 * gauss(rng), p.pitch_deg,
                       p.roll_deg + 0.012 * jitter + 0.003 * gauss(rng), p.roll_deg);
  }
  fixture_write(dir / "diagnostics/attitude_smoothing.csv", att);

  // targets.csv (SPEC 3) and the list in report.json.
  const auto targets = fixture_targets(o);
  std::string tcsv = "id,role,status,time_s,east_m,north_m,height_m,d_east_m,d_north_m,d_height_m\n";
  nlohmann::json list = nlohmann::json::array(), used = nlohmann::json::array(), rejected = nlohmann::json::array();
  double ch = 0, cv = 0, chmax = 0, cvmax = 0;
  int checks = 0, checks_total = 0;
  for (const auto& x : targets) {
    const double time = t0 + o.static_s + x.chainage_m / o.speed_m_s;
    const bool found = x.status != "not_found";
    if (found) {
      tcsv += fmt::format("{},{},{},{:.3f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f}\n", x.id, x.role, x.status, time, x.e + x.de,
                          x.n + x.dn, x.h + x.dh, x.de, x.dn, x.dh);
    } else {
      tcsv += fmt::format("{},{},{},,,,,,,\n", x.id, x.role, x.status);
    }
    if (x.status == "used") used.push_back(x.id);
    if (x.status == "rejected") rejected.push_back({{"id", x.id}, {"reason", "residual 62 mm > 3 sigma"}});
    if (x.role == "check") {
      ++checks_total;
      if (found) {
        ++checks;
        ch += std::hypot(x.de, x.dn);
        cv += std::fabs(x.dh);
        chmax = std::max(chmax, std::hypot(x.de, x.dn));
        cvmax = std::max(cvmax, std::fabs(x.dh));
      }
    }
    list.push_back({{"id", x.id}, {"role", x.role}, {"status", x.status}, {"surveyed_east_m", x.e}, {"surveyed_north_m", x.n},
                    {"surveyed_height_m", x.h}, {"east_m", found ? nlohmann::json(x.e + x.de) : nlohmann::json()},
                    {"north_m", found ? nlohmann::json(x.n + x.dn) : nlohmann::json()},
                    {"height_m", found ? nlohmann::json(x.h + x.dh) : nlohmann::json()},
                    {"d_east_m", found ? nlohmann::json(x.de) : nlohmann::json()},
                    {"d_north_m", found ? nlohmann::json(x.dn) : nlohmann::json()},
                    {"d_height_m", found ? nlohmann::json(x.dh) : nlohmann::json()}, {"points", found ? 140 : 0},
                    {"fit_residual_m", found ? nlohmann::json(0.0011) : nlohmann::json()}});
  }
  fixture_write(dir / "targets.csv", tcsv);

  // cloud/: a circular lining, ring joints every 1.2 m, targets as bright discs.
  std::uint64_t points_out = 0;
  nlohmann::json tiles = nlohmann::json::array();
  if (o.cloud) {
    fs::create_directories(dir / "cloud");
    std::map<int, std::unique_ptr<LasWriter>> writers;
    std::map<int, std::uint64_t> tile_points;
    std::vector<LasPoint> profile;
    for (double c = 0.0; c < o.length_m; c += o.profile_spacing_m) {
      const FixturePose p = fixture_pose_at(c);
      const double hd = deg_to_rad(p.heading_deg);
      const double time = t0 + o.static_s + c / o.speed_m_s;
      const bool joint = std::fmod(c, 1.2) < 0.03;
      profile.clear();
      for (int k = 0; k < o.points_per_profile; ++k) {
        const double scan_deg = -180.0 + 360.0 * (k + 0.5) / o.points_per_profile;
        const double a = deg_to_rad(scan_deg + 180.0);  // unrolled angle: 0 = crown, + = left
        // Beam from the scanner (on the axis for simplicity) to the lining; the bed at the bottom.
        double left = kTunnelRadius * std::sin(a), up = kAxisHeight + kTunnelRadius * std::cos(a);
        if (up < 0.0) {
          const double f = kAxisHeight / (kAxisHeight - up);
          left *= f;
          up = 0.0;
        }
        LasPoint pt;
        pt.x = p.e - left * std::cos(hd);
        pt.y = p.n + left * std::sin(hd);
        pt.z = p.h + up;
        pt.gps_time = time + k * (1.0 / 55.0) / o.points_per_profile;
        double inten = 21000.0 + 2500.0 * std::sin(a * 3.0 + c / 17.0) + 1500.0 * gauss(rng);
        if (up == 0.0) inten = 9000.0 + 1000.0 * gauss(rng);
        if (joint) inten *= 0.45;
        for (const auto& x : targets) {
          if (std::hypot(pt.x - x.e, pt.y - x.n, pt.z - x.h) < 0.075 + 0.5 * o.profile_spacing_m) inten = 62000.0;
        }
        pt.intensity = static_cast<std::uint16_t>(std::clamp(inten, 0.0, 65535.0));
        pt.scan_angle_deg = static_cast<float>(scan_deg);
        pt.chainage_m = c;
        profile.push_back(pt);
      }
      const int tile = static_cast<int>(std::floor(c / o.tile_length_m));
      auto& w = writers[tile];
      if (!w) {
        LasWriterOptions lo;
        lo.chainage_extra_bytes = true;
        w = std::make_unique<LasWriter>(dir / "cloud" / (format_chainage(tile * o.tile_length_m, 0) + ".las"), lo);
      }
      w->write(profile);
      tile_points[tile] += profile.size();
      points_out += profile.size();
    }
    for (auto& [tile, w] : writers) {
      w->close();
      tiles.push_back({{"file", "cloud/" + format_chainage(tile * o.tile_length_m, 0) + ".las"}, {"points", tile_points[tile]}});
    }
  }

  nlohmann::json j;
  j["tmls_version"] = "0.1.0";
  j["survey"] = {{"name", "fixture-260m"}, {"crs", ""}, {"length_m", o.length_m}, {"duration_s", total_s},
                 {"start_chainage_m", 0.0}, {"end_chainage_m", o.length_m}, {"start_time_s", t0}, {"end_time_s", t0 + total_s}};
  j["method"] = "default";
  auto ref = [&](double v) { return o.reference ? nlohmann::json(v) : nlohmann::json(); };
  j["trajectory"] = {{"reference", o.reference},
                     {"lateral_mean_abs_m", ref(lat_sum / count)}, {"lateral_max_abs_m", ref(lat_max)},
                     {"vertical_mean_abs_m", ref(ver_sum / count)}, {"vertical_max_abs_m", ref(ver_max)},
                     {"lateral_rms_m", ref(0.003)}, {"vertical_rms_m", ref(0.002)},
                     {"before", {{"lateral_mean_abs_m", ref(lat_b_sum / count)}, {"lateral_max_abs_m", ref(lat_b_max)},
                                 {"vertical_mean_abs_m", ref(ver_b_sum / count)}, {"vertical_max_abs_m", ref(ver_b_max)}}},
                     {"table", o.reference ? table : nlohmann::json::array()}};
  j["targets"] = {{"control", {{"used", used}, {"rejected", rejected}}},
                  {"check", {{"horizontal_mean_m", checks ? nlohmann::json(ch / checks) : nlohmann::json()},
                             {"vertical_mean_m", checks ? nlohmann::json(cv / checks) : nlohmann::json()},
                             {"horizontal_max_m", checks ? nlohmann::json(chmax) : nlohmann::json()},
                             {"vertical_max_m", checks ? nlohmann::json(cvmax) : nlohmann::json()},
                             {"found", checks}, {"total", checks_total}}},
                  {"list", list},
                  {"unmatched_clusters", 1}};
  j["points"] = {{"in", points_out + points_out / 50}, {"out", points_out}, {"filtered", {{"near_range", points_out / 50}}}};
  j["tiles"] = tiles;
  j["stages"] = nlohmann::json::array({{{"name", "read survey"}, {"seconds", 0.42}, {"items_per_s", 2.1e6}},
                                       {{"name", "dead reckoning"}, {"seconds", 0.05}, {"items_per_s", 1.0e6}},
                                       {{"name", "target extraction"}, {"seconds", 1.9}, {"items_per_s", 4.2e6}},
                                       {{"name", "trajectory estimation"}, {"seconds", 0.8}, {"items_per_s", nullptr}},
                                       {{"name", "point cloud"}, {"seconds", 2.7}, {"items_per_s", 3.1e6}}});
  j["warnings"] = nlohmann::json::array({"control target T3 rejected: residual 62 mm > 3 sigma"});
  fixture_write(dir / "report.json", j.dump(2));
  return j;
}

}  // namespace tmls::report::fixture

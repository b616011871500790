// trajectory.sbet against PROJ's command-line cs2cs on the same epochs.
#include "tmls/io/trajectory_sbet.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "io_test_util.hpp"
#include "tmls/core/angles.hpp"

namespace tmls {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;

// A trolley on a 300 m radius curve near 118.3 E 40.0 N in UTM 50N, 1 m/s, 10 Hz,
// rising 2 per mille, rolling with cant.
Trajectory curve() {
  Trajectory t;
  const Vec3 centre(525000.0, 4428000.0, 45.0);
  const double radius = 300.0, speed = 1.0;
  for (int k = 0; k < 600; ++k) {
    const double time = 345600.0 + 0.1 * k;
    const double a = speed * 0.1 * k / radius;  // angle travelled, clockwise
    t.time_s.push_back(time);
    t.chainage_m.push_back(speed * 0.1 * k);
    t.position_nav.push_back(centre + Vec3(-radius * std::cos(a), radius * std::sin(a), 0.002 * speed * 0.1 * k));
    Attitude att;
    att.heading = wrap_two_pi(a);  // going north at first, turning right
    att.pitch = std::atan(0.002);
    att.roll = std::asin(0.12 / 1.5);
    t.attitude.push_back(att);
  }
  return t;
}

std::vector<std::array<double, kSbetFields>> read_sbet(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::array<double, kSbetFields>> out;
  std::array<double, kSbetFields> r;
  while (in.read(reinterpret_cast<char*>(r.data()), kSbetRecordBytes)) out.push_back(r);
  return out;
}

// cs2cs from the grid to geographic coordinates of the CRS's datum: latitude and
// longitude in degrees, one line per epoch.
std::vector<std::pair<double, double>> cs2cs(const fs::path& dir, const Trajectory& t, const char* from,
                                             const char* to) {
  const fs::path in = dir / "en.txt", out = dir / "latlon.txt";
  {
    std::ofstream f(in);
    f.precision(17);
    for (const Vec3& p : t.position_nav) f << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  }
  const std::string cmd = std::string("cs2cs -f %.14f ") + from + " " + to + " < '" + in.string() + "' > '" +
                          out.string() + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd << " (proj-bin installed?)";
  std::vector<std::pair<double, double>> ll;
  std::ifstream f(out);
  std::string line;
  while (std::getline(f, line)) {
    std::istringstream s(line);
    double lat = 0.0, lon = 0.0;
    s >> lat >> lon;  // EPSG:4326 axis order: latitude, longitude
    ll.emplace_back(lat, lon);
  }
  return ll;
}

TEST(TrajectorySbet, LatitudeLongitudeAgreeWithCs2cs) {
  ScratchDir dir;
  const Trajectory t = curve();
  const Crs crs = Crs::resolve("EPSG:32650", "survey.toml");
  write_trajectory_sbet(dir / "trajectory.sbet", t, crs);
  EXPECT_EQ(fs::file_size(dir / "trajectory.sbet"), t.size() * 136);
  const auto records = read_sbet(dir / "trajectory.sbet");
  ASSERT_EQ(records.size(), t.size());
  const auto ll = cs2cs(dir.path(), t, "EPSG:32650", "EPSG:4326");
  ASSERT_EQ(ll.size(), t.size());
  for (std::size_t k = 0; k < t.size(); ++k) {
    const auto& r = records[k];
    EXPECT_EQ(r[sbet::kTime], t.time_s[k]);
    EXPECT_NEAR(r[sbet::kLatitude], deg_to_rad(ll[k].first), 1e-11) << k;  // 0.06 mm
    EXPECT_NEAR(r[sbet::kLongitude], deg_to_rad(ll[k].second), 1e-11) << k;
    EXPECT_EQ(r[sbet::kAltitude], t.position_nav[k].z());
    EXPECT_EQ(r[sbet::kRoll], t.attitude[k].roll);
    EXPECT_EQ(r[sbet::kPitch], t.attitude[k].pitch);
    EXPECT_EQ(r[sbet::kWander], 0.0);
  }
}

TEST(TrajectorySbet, TrueHeadingAndVelocityFromTheGeographicTrack) {
  ScratchDir dir;
  const Trajectory t = curve();
  const Crs crs = Crs::resolve("EPSG:32650", "survey.toml");
  write_trajectory_sbet(dir / "trajectory.sbet", t, crs);
  const auto records = read_sbet(dir / "trajectory.sbet");
  const auto ll = cs2cs(dir.path(), t, "EPSG:32650", "EPSG:4326");
  ASSERT_EQ(ll.size(), t.size());
  // The true azimuth of the motion from cs2cs's latitudes and longitudes (WGS 84
  // meridian and prime-vertical radii): the trolley's forward axis, so its heading.
  const double a = 6378137.0, e2 = 0.00669437999014;
  for (std::size_t k = 1; k + 1 < t.size(); k += 37) {
    const double lat = deg_to_rad(ll[k].first);
    const double s2 = std::sin(lat) * std::sin(lat);
    const double M = a * (1 - e2) / std::pow(1 - e2 * s2, 1.5), N = a / std::sqrt(1 - e2 * s2);
    const double dn = M * deg_to_rad(ll[k + 1].first - ll[k - 1].first);
    const double de = N * std::cos(lat) * deg_to_rad(ll[k + 1].second - ll[k - 1].second);
    const double dt = t.time_s[k + 1] - t.time_s[k - 1];
    const double azimuth = std::atan2(de, dn);
    EXPECT_NEAR(wrap_pi(records[k][sbet::kHeading] - azimuth), 0.0, 2e-6) << k;
    EXPECT_NEAR(records[k][sbet::kVelocityX], de / dt, 2e-5) << k;
    EXPECT_NEAR(records[k][sbet::kVelocityY], dn / dt, 2e-5) << k;
    EXPECT_NEAR(records[k][sbet::kVelocityZ], 0.002, 1e-9) << k;
    // Turning right at 1/300 rad/s about the body's down axis (SBET z down).
    EXPECT_NEAR(records[k][sbet::kRateZ], 1.0 / 300.0, 1e-4) << k;
    // Centripetal acceleration v^2/r towards the centre, on the right: SBET +y.
    EXPECT_NEAR(records[k][sbet::kAccelY], 1.0 / 300.0, 2e-4) << k;
  }
}

}  // namespace
}  // namespace tmls

// The section analysis against the simulator's known truth: a squatted ring, a local
// intrusion into the envelope on a canted curve, and a second epoch with a known change
// (docs/analysis.md#accuracy). Two surveys are simulated and processed once for all
// the checks (about half a minute on a loaded machine: hence Slow).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>

#include "tmls/analysis/compare.hpp"
#include "tmls/analysis/sections.hpp"
#include "tmls/io/csv.hpp"
#include "tmls/pipeline/process.hpp"
#include "tmls/sim/simulator.hpp"

namespace tmls::analysis {
namespace {

namespace fs = std::filesystem;
using Kind = sim::HorizontalElement::Kind;

constexpr double kR = 2.7;
constexpr double kSquat1 = 0.004, kSquat2 = 0.0065;          // semi-axis change, epoch 1 and 2
constexpr double kSquatFrom = 8.0, kSquatTo = 14.0;          // chainage
constexpr double kIntrusionFrom = 31.0, kIntrusionTo = 34.0;
constexpr double kIntrusionDepth = 0.60;                      // face at radius 2.10 m, crown 3.85 m above rail
constexpr double kCant = 0.08;

sim::ScenarioConfig scenario(std::uint64_t seed, double squat) {
  sim::ScenarioConfig c = sim::make_scenario("paper-260m", seed);
  c.name = "sections-truth";
  // Straight (the squatted rings), a spiral, then a canted curve (the intrusion); level.
  c.alignment.horizontal = {{Kind::Straight, 20.0}, {Kind::Spiral, 8.0}, {Kind::Arc, 100.0, 400.0, 1, kCant}};
  c.alignment.start_grade = 0.0;
  c.alignment.vertical = {};
  c.motion.travel_length_m = 40.0;
  c.motion.static_start_s = 6.0;
  c.motion.static_end_s = 6.0;
  c.scanner.record_static_s = 1.0;
  c.scan_profiles_per_s = 20.0;
  c.scan_points_per_profile = 2000;
  c.targets = {{"C1", 2.0, sim::TargetSide::Left, 1.6, true},
               {"K1", 16.0, sim::TargetSide::Right, 2.2, false},
               {"C2", 22.0, sim::TargetSide::Right, 1.2, true},
               {"C3", 38.0, sim::TargetSide::Left, 2.0, true}};
  c.tunnel.deformations = {{kSquatFrom, kSquatTo, squat, 0.0}};
  c.tunnel.intrusions = {{kIntrusionFrom, kIntrusionTo, 75.0 * std::numbers::pi / 180.0, 105.0 * std::numbers::pi / 180.0, kIntrusionDepth}};
  return c;
}

// The envelope of the test, track frame: a chamfered box 3.4 m wide, 3.9 m high.
const std::vector<Vec2> kEnvelope = {{-1.7, 0.15}, {1.7, 0.15}, {1.7, 3.2}, {1.2, 3.9}, {-1.2, 3.9}, {-1.7, 3.2}};

class SectionsSimSlow : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(fs::path(TMLS_BINARY_DIR) / "test-output" / ("sections-sim-" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    fs::create_directories(*root_);
    {
      std::ofstream e(*root_ / "envelope.csv");
      e << "# test envelope\nacross_m,above_rail_m\n";
      for (const Vec2& v : kEnvelope) e << v.x() << "," << v.y() << "\n";
      std::ofstream d(*root_ / "design.toml");
      d << "[design]\nradius_m = 2.7\naxis_height_m = 1.75\n";
    }
    for (int epoch : {1, 2}) {
      const fs::path dir = *root_ / ("epoch" + std::to_string(epoch));
      sim::simulate_survey(scenario(epoch == 1 ? 11 : 12, epoch == 1 ? kSquat1 : kSquat2), dir);
      pipeline::ProcessOptions p;
      p.survey = dir / "survey";
      p.out_dir = dir / "out";
      p.write_html = false;
      pipeline::run_process(p);
      SectionsOptions o;
      o.out_dir = p.out_dir;
      o.at_m = {4.0, 10.0, 11.0, 12.0, 18.0, 32.0, 32.5, 33.0};
      o.design_file = *root_ / "design.toml";
      o.envelope_file = *root_ / "envelope.csv";
      const SectionsRun run = compute_sections(o);
      write_sections(o.out_dir, run, o);
      (epoch == 1 ? run1_ : run2_) = new SectionsRun(run);
    }
  }
  static void TearDownTestSuite() {
    if (!std::getenv("TMLS_KEEP_TEST_OUTPUT")) fs::remove_all(*root_);
    delete run1_;
    delete run2_;
    delete root_;
  }
  static const SectionResult& at(const SectionsRun& run, double c) {
    for (const auto& s : run.sections)
      if (std::abs(s.frame.chainage_m - c) < 1e-6) return s;
    throw std::runtime_error("no section");
  }
  static fs::path* root_;
  static SectionsRun* run1_;
  static SectionsRun* run2_;
};
fs::path* SectionsSimSlow::root_ = nullptr;
SectionsRun* SectionsSimSlow::run1_ = nullptr;
SectionsRun* SectionsSimSlow::run2_ = nullptr;

TEST_F(SectionsSimSlow, RoundRingsWithin1mm) {
  for (double c : {4.0, 18.0}) {
    const SectionResult& s = at(*run1_, c);
    ASSERT_EQ(s.fit.status, SectionStatus::Ok) << c << " " << s.fit.reason;
    EXPECT_NEAR(s.fit.circle.radius_m, kR, 0.001) << c;
    EXPECT_NEAR(s.fit.horizontal_diameter_m, 2 * kR, 0.001) << c;
    EXPECT_NEAR(s.fit.vertical_diameter_m, 2 * kR, 0.001) << c;
    EXPECT_NEAR(s.fit.circle.centre.x(), 0.0, 0.002) << c;
    EXPECT_NEAR(s.fit.circle.centre.y(), 1.75, 0.002) << c;
    EXPECT_LT(s.fit.ovality(), 3e-4) << c;
    // The design (axis 1.75 m above the measured track centre): the offsets are the centre's.
    ASSERT_TRUE(s.design_axis);
    EXPECT_NEAR(s.fit.circle.centre.y() - s.design_axis->centre.y(), 0.0, 0.002);
    std::printf("K%.0f: radius %.5f m, H %.5f V %.5f, ovality %.6f, rms %.2f mm, %zu of %zu points lining\n", c, s.fit.circle.radius_m,
                s.fit.horizontal_diameter_m, s.fit.vertical_diameter_m, s.fit.ovality(), s.fit.rms_m * 1e3, s.fit.inliers, s.fit.points);
  }
}

TEST_F(SectionsSimSlow, SquattedRingsWithin1mm) {
  for (double c : {10.0, 11.0, 12.0}) {
    const SectionResult& s = at(*run1_, c);
    ASSERT_EQ(s.fit.status, SectionStatus::Ok) << c << " " << s.fit.reason;
    EXPECT_NEAR(s.fit.horizontal_diameter_m, 2 * (kR + kSquat1), 0.001) << c;
    EXPECT_NEAR(s.fit.vertical_diameter_m, 2 * (kR - kSquat1), 0.001) << c;
    EXPECT_NEAR(s.fit.ellipse.semi_major_m, kR + kSquat1, 0.001) << c;
    EXPECT_NEAR(s.fit.ellipse.semi_minor_m, kR - kSquat1, 0.001) << c;
    // Ovality (a - b) / R: truth 2 * 4 mm / 2.7 m = 0.00296.
    EXPECT_NEAR(s.fit.ovality(), 2 * kSquat1 / kR, 2e-4) << c;
    const double axis_deg = s.fit.ellipse.major_axis_rad * 180.0 / std::numbers::pi;
    EXPECT_LT(std::min(axis_deg, 180.0 - axis_deg), 3.0) << c;  // squat: the major axis is across
    std::printf("K%.0f: H %.5f (truth %.5f), V %.5f (truth %.5f), a %.5f b %.5f, ovality %.6f (truth %.6f), axis %.2f deg\n", c,
                s.fit.horizontal_diameter_m, 2 * (kR + kSquat1), s.fit.vertical_diameter_m, 2 * (kR - kSquat1), s.fit.ellipse.semi_major_m,
                s.fit.ellipse.semi_minor_m, s.fit.ovality(), 2 * kSquat1 / kR, axis_deg);
  }
}

// Truth: the intrusion's face is the arc of radius R - depth round the axis (1.75 m above
// the track centre, vertical), 75 to 105 deg; the envelope rolls with the cant.
double true_intrusion_clearance(double roll_rad) {
  Envelope e{kEnvelope};
  SectionFrame f;
  f.roll_rad = roll_rad;
  double best = INFINITY;
  for (int i = 0; i <= 30000; ++i) {
    const double a = (75.0 + 30.0 * i / 30000.0) * std::numbers::pi / 180.0;
    const Vec2 p = Vec2(0.0, 1.75) + (kR - kIntrusionDepth) * Vec2(std::cos(a), std::sin(a));
    const Vec2 t = f.section_to_track(p);
    const double d = e.boundary_distance(t);
    best = std::min(best, e.contains(t) ? -d : d);
  }
  return best;
}

TEST_F(SectionsSimSlow, IntrusionClearanceWithin2mm) {
  const double roll = std::asin(kCant / 1.5);  // SPEC 1, on the arc
  const double truth = true_intrusion_clearance(roll);
  ASSERT_LT(truth, -0.03);  // the test's geometry: a violation of about 5 cm
  for (double c : {32.0, 32.5, 33.0}) {
    const SectionResult& s = at(*run1_, c);
    ASSERT_TRUE(s.clearance);
    EXPECT_NEAR(s.frame.roll_rad, roll, 2e-4) << c;
    EXPECT_NEAR(s.clearance->min_clearance_m, truth, 0.002) << c;
    EXPECT_GT(s.clearance->violations.size(), 10u) << c;
    std::printf("K%.1f: clearance %.5f m (truth %.5f), %zu points inside, roll %.4f deg\n", c, s.clearance->min_clearance_m, truth,
                s.clearance->violations.size(), s.frame.roll_rad * 180.0 / std::numbers::pi);
  }
  // Away from the intrusion nothing violates the envelope (the lining is 0.47 m clear or more).
  for (double c : {4.0, 18.0}) {
    EXPECT_TRUE(at(*run1_, c).clearance->violations.empty()) << c;
    EXPECT_GT(at(*run1_, c).clearance->min_clearance_m, 0.1) << c;
  }
}

TEST_F(SectionsSimSlow, EpochChangeWithin1mm) {
  const auto changes = compare_surveys(*root_ / "epoch1" / "out", *root_ / "epoch2" / "out");
  const double dH = 2 * (kSquat2 - kSquat1), dV = -2 * (kSquat2 - kSquat1);
  int checked = 0;
  for (const SectionChange& c : changes) {
    if (c.chainage_m > 30.0) continue;  // the intrusion is the same in both
    ASSERT_TRUE(c.ok()) << c.chainage_m << " " << c.status;
    const bool squat = c.chainage_m > kSquatFrom && c.chainage_m < kSquatTo;
    EXPECT_NEAR(c.horizontal_b_m - c.horizontal_a_m, squat ? dH : 0.0, 0.001) << c.chainage_m;
    EXPECT_NEAR(c.vertical_b_m - c.vertical_a_m, squat ? dV : 0.0, 0.001) << c.chainage_m;
    // The axis does not move (the trolley's track centre is the frame: the estimate's
    // error between the two surveys, about 1 mm, is the shift's error).
    EXPECT_LT(c.axis_shift.norm(), 0.002) << c.chainage_m;
    // Radial change: + across (spring lines), - at crown.
    if (squat) {
      EXPECT_GT(c.radial_max_m, 0.5 * (kSquat2 - kSquat1));
      EXPECT_LT(c.radial_min_m, -0.5 * (kSquat2 - kSquat1));
    }
    std::printf("K%.0f: dH %.5f (truth %.5f), dV %.5f (truth %.5f), axis shift %.2f / %.2f mm\n", c.chainage_m,
                c.horizontal_b_m - c.horizontal_a_m, squat ? dH : 0.0, c.vertical_b_m - c.vertical_a_m, squat ? dV : 0.0,
                c.axis_shift.x() * 1e3, c.axis_shift.y() * 1e3);
    ++checked;
  }
  EXPECT_EQ(checked, 5);
}

TEST_F(SectionsSimSlow, WritesTheFiles) {
  const fs::path dir = *root_ / "epoch1" / "out" / "sections";
  for (const char* f : {"sections.csv", "section_status.csv", "sections.dxf", "sections.json", "design.csv", "deviation_map.csv",
                        "clearance.csv", "clearance_violations.csv", "envelope.csv", "points/K0+010.000.csv"}) {
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  }
  std::ifstream in(dir / "sections.csv");
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header,
            "chainage_m,points,centre_across_m,centre_up_m,radius_m,horizontal_diameter_m,vertical_diameter_m,semi_major_m,"
            "semi_minor_m,major_axis_deg,ovality,rms_m,max_residual_m");
}

}  // namespace
}  // namespace tmls::analysis

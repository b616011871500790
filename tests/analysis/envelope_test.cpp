// Envelope polygon: reading, containment, distances, cant rolling, bad files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "tmls/analysis/clearance.hpp"
#include "tmls/core/error.hpp"

namespace tmls::analysis {
namespace {

namespace fs = std::filesystem;

fs::path write(const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("tmls-envelope-" + std::to_string(::getpid()) + ".csv");
  std::ofstream(p) << text;
  return p;
}

TEST(Envelope, ReadsContainsAndMeasures) {
  const Envelope e = read_envelope_csv(write("# box\nacross_m,above_rail_m\n-1,0.2\n1,0.2\n1,3\n-1,3\n-1,0.2\n"));
  ASSERT_EQ(e.vertices.size(), 4u);  // the closing vertex is dropped
  EXPECT_DOUBLE_EQ(e.min_above_rail_m(), 0.2);
  EXPECT_TRUE(e.contains(Vec2(0.0, 1.0)));
  EXPECT_FALSE(e.contains(Vec2(1.5, 1.0)));
  EXPECT_NEAR(e.boundary_distance(Vec2(1.5, 1.0)), 0.5, 1e-12);
  EXPECT_NEAR(e.boundary_distance(Vec2(0.9, 1.0)), 0.1, 1e-12);
  EXPECT_NEAR(e.boundary_distance(Vec2(2.0, 4.0)), std::sqrt(2.0), 1e-12);
}

TEST(Envelope, RollsWithTheCant) {
  // SPEC 1: roll + = left side up. A point 1 m left at rail height is raised by sin(roll).
  SectionFrame f;
  f.roll_rad = 5.0 * std::numbers::pi / 180.0;
  const Vec2 s = f.track_to_section(Vec2(1.0, 0.0));
  EXPECT_NEAR(s.x(), 0.99619, 1e-5);
  EXPECT_NEAR(s.y(), 0.08716, 1e-5);
  const Vec2 back = f.section_to_track(s);
  EXPECT_NEAR(back.x(), 1.0, 1e-12);
  EXPECT_NEAR(back.y(), 0.0, 1e-12);
  // Clearance: a wall point 1.2 m left, 1.0 m up in the section; rolled envelope edge at across 1.
  const Envelope e{{{-1, 0.2}, {1, 0.2}, {1, 3}, {-1, 3}}};
  const auto c = section_clearance(f, std::vector<Vec2>{{1.2, 1.0}, {0.5, 1.0}, {0.0, -0.3}}, e);
  EXPECT_EQ(c.points, 2u);  // the bed point is below the envelope
  ASSERT_EQ(c.violations.size(), 1u);
  const Vec2 t = f.section_to_track(Vec2(0.5, 1.0));
  EXPECT_NEAR(c.violations[0].clearance_m, -(1.0 - t.x()), 1e-12);
  EXPECT_NEAR(c.min_clearance_m, -(1.0 - t.x()), 1e-12);
}

TEST(Envelope, BadFilesNameTheLine) {
  auto line_of = [](const std::string& text) -> std::size_t {
    try {
      read_envelope_csv(write(text));
    } catch (const InputError& e) {
      return e.line();
    }
    return 0;
  };
  EXPECT_EQ(line_of("across_m,above_rail_m\n-1,0.2\n1,x\n"), 3u);
  EXPECT_EQ(line_of("across_m,above_rail_m\n-1,0.2\n1,0.2\n"), 3u);               // 2 vertices
  EXPECT_EQ(line_of("across_m,above_rail_m\n-1,0\n1,3\n1,0\n-1,3\n"), 4u);         // a bow tie
  EXPECT_EQ(line_of("across_m,above_rail_m\n0,0\n1,1\n2,2\n"), 2u);                // no area
  EXPECT_EQ(line_of("across_m,height\n0,0\n"), 1u);                                 // missing column
  EXPECT_THROW(read_envelope_csv("/nonexistent/envelope.csv"), InputError);
}

}  // namespace
}  // namespace tmls::analysis

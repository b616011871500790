// LandXML alignments against closed-form geometry, and the errors for bad files.
#include "tmls/analysis/landxml.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "tmls/analysis/design.hpp"
#include "tmls/core/error.hpp"

namespace tmls::analysis {
namespace {

namespace fs = std::filesystem;

fs::path write(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / ("tmls-landxml-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / name) << text;
  return dir / name;
}

// A 100 m line north, a clothoid of 40 m into R 400 to the right, then the 400 m arc.
// Spiral end by the clothoid series x = L - L^3/(40 R^2), y = L^2/(6R) - L^4/(336 R^3)
// (independent of the integrator under test).
std::string alignment_xml(const std::string& extra_element = "") {
  const double L = 40.0, R = 400.0;
  const double x = L - std::pow(L, 3) / (40 * R * R) + std::pow(L, 5) / (3456 * std::pow(R, 4));
  const double y = L * L / (6 * R) - std::pow(L, 4) / (336 * std::pow(R, 3));
  const double N1 = 100.0 + x, E1 = y;  // spiral end
  const double psi1 = L / (2 * R);      // heading at its end
  const double cE = E1 + R * std::cos(psi1), cN = N1 - R * std::sin(psi1);  // centre to the right
  const double psi2 = psi1 + 50.0 / R;  // 50 m of arc
  const double E2 = cE - R * std::cos(psi2), N2 = cN + R * std::sin(psi2);
  char buf[2000];
  std::snprintf(buf, sizeof buf, R"(<?xml version="1.0"?>
<LandXML xmlns="http://www.landxml.org/schema/LandXML-1.2" version="1.2">
  <Alignments>
    <Alignment name="T1" staStart="1000" length="190">
      <CoordGeom>
        <Line length="100"><Start>0 0</Start><End>100 0</End></Line>
        <Spiral length="40" radiusStart="INF" radiusEnd="400" rot="cw" spiType="clothoid">
          <Start>100 0</Start><PI>%.9f 0</PI><End>%.9f %.9f</End></Spiral>
        <Curve rot="cw" radius="400" length="50"><Start>%.9f %.9f</Start><Center>%.9f %.9f</Center><End>%.9f %.9f</End></Curve>%s
      </CoordGeom>
      <Profile><ProfAlign name="P1">
        <PVI>1000 50</PVI><ParaCurve length="100">1100 51</ParaCurve><PVI>1190 50.1</PVI>
      </ProfAlign></Profile>
    </Alignment>
  </Alignments>
</LandXML>
)",
                100.0 + 2.0 * L / 3.0, N1, E1, N1, E1, cN, cE, N2, E2, extra_element.c_str());
  return buf;
}

TEST(LandXml, LineSpiralCurveAgainstClosedForm) {
  const DesignAlignment a = read_landxml_alignment(write("a.xml", alignment_xml()));
  ASSERT_EQ(a.elements.size(), 3u);
  EXPECT_NEAR(a.length_m(), 190.0, 1e-9);
  EXPECT_EQ(a.start_station_m, 1000.0);
  // On the line: station 1050, 2 m to the left (west) of it.
  const auto p = a.project(Vec2(-2.0, 50.0));
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->station_m, 1050.0, 1e-9);
  EXPECT_NEAR(p->offset_m, 2.0, 1e-9);
  // End of the spiral: heading L / (2R), position from the series (joins within 5 mm by
  // construction, and at 1e-6 m here).
  const AlignmentPoint e = a.at(140.0);
  EXPECT_NEAR(e.heading_rad, 40.0 / 800.0, 1e-12);
  EXPECT_NEAR(e.en.x(), a.elements[2].start_en.x(), 1e-6);
  EXPECT_NEAR(e.en.y(), a.elements[2].start_en.y(), 1e-6);
  // On the arc: a point 1.5 m right of the alignment at distance 165.
  const AlignmentPoint q = a.at(165.0);
  const Vec2 right(std::cos(q.heading_rad), -std::sin(q.heading_rad));
  const auto pq = a.project(q.en + 1.5 * right);
  ASSERT_TRUE(pq);
  EXPECT_NEAR(pq->distance_m, 165.0, 1e-7);
  EXPECT_NEAR(pq->offset_m, -1.5, 1e-7);
  // Beyond the ends: no projection.
  EXPECT_FALSE(a.project(Vec2(0.0, -20.0)));
}

TEST(LandXml, ProfileWithParabolicCurve) {
  const DesignAlignment a = read_landxml_alignment(write("p.xml", alignment_xml()));
  ASSERT_TRUE(a.has_profile());
  // Grades +1 % then -1 %; the parabola over 1050..1150 sags the vertex by (g1 - g2) L / 8.
  EXPECT_NEAR(a.elevation(1020.0), 50.2, 1e-12);
  EXPECT_NEAR(a.elevation(1100.0), 51.0 - 0.02 * 100.0 / 8.0, 1e-12);
  EXPECT_NEAR(a.elevation(1060.0), 50.5 + 0.01 * 10 - 0.02 / 200.0 * 100.0, 1e-12);
  EXPECT_NEAR(a.elevation(1170.0), 51.0 - 0.01 * 70.0, 1e-12);
}

void expect_error(const std::string& text, std::size_t line, const std::string& what) {
  const fs::path p = write("bad.xml", text);
  try {
    read_landxml_alignment(p);
    FAIL() << "no error for: " << what;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), p.string());
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(LandXml, BadFilesNameLineAndWhatWasExpected) {
  expect_error("<LandXML><Alignments><Alignment>\n<CoordGeom><Line><Start>0 0</Start></Line>\n", 2, "well-formed XML");
  expect_error("<LandXML><Alignments><Alignment><CoordGeom>\n<Line><Start>0 0</Start></Line></CoordGeom></Alignment></Alignments></LandXML>", 2,
               "expected a <End> point");
  expect_error("<LandXML><Alignments><Alignment><CoordGeom>\n<Line><Start>0 0</Start><End>a b</End></Line></CoordGeom></Alignment></Alignments></LandXML>", 2,
               "expected numbers");
  expect_error("<LandXML><Alignments><Alignment><CoordGeom>\n<Spiral length=\"40\" rot=\"cw\" spiType=\"cubic\"><Start>0 0</Start></Spiral>"
               "</CoordGeom></Alignment></Alignments></LandXML>", 2, "clothoid");
  expect_error("<LandXML><Alignments><Alignment><CoordGeom><Line><Start>0 0</Start><End>10 0</End></Line>\n"
               "<Line><Start>10 1</Start><End>20 0</End></Line></CoordGeom></Alignment></Alignments></LandXML>", 2,
               "start where the one before ends");
  expect_error("<LandXML><Alignments><Alignment><CoordGeom><Line><Start>0 0</Start><End>10 0</End></Line>\n"
               "<Arc/></CoordGeom></Alignment></Alignments></LandXML>", 2, "expected <Line>, <Curve> or <Spiral>");
  // A bad alignment named by a design file: the XML's file and line.
  std::string xml = alignment_xml("\n<Curve rot=\"left\"/>");
  const std::size_t line = 1 + std::count(xml.begin(), xml.begin() + xml.find("<Curve rot=\"left\""), '\n');
  expect_error(xml, line, "rot=\"cw\"");
}

TEST(Design, TomlErrorsNameLineAndKey) {
  auto check = [](const std::string& text, std::size_t line, const std::string& what) {
    const fs::path p = write("design.toml", text);
    try {
      read_design_toml(p);
      FAIL() << "no error for: " << what;
    } catch (const InputError& e) {
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  check("[design]\nradius_m = \"big\"\naxis_height_m = 1.75\n", 2, "expected a number");
  check("[design]\naxis_height_m = 1.75\n", 1, "radius_m");
  check("[design]\nradius_m = 2.7\naxis_height_m = 1.75\nradius = 3\n", 4, "unknown key");
  check("[design]\nradius_m = -2.7\naxis_height_m = 1.75\n", 2, "radius > 0");
  check("[design\n", 1, "expected TOML");
  const fs::path good = write("good.toml", "[design]\nradius_m = 2.7\naxis_height_m = 1.75\nalignment = \"a.xml\"\n");
  write("a.xml", alignment_xml());
  const Design d = read_design_toml(good);
  ASSERT_TRUE(d.alignment);
  EXPECT_EQ(d.alignment->name, "T1");
  // A section 0.3 m left of the line at station 1050, track 0.05 m above the profile.
  SectionFrame f;
  f.origin_nav = Vec3(-0.3, 50.0, 50.5 + 0.05);
  const auto axis = design_axis_at(d, f);
  ASSERT_TRUE(axis);
  EXPECT_NEAR(axis->station_m, 1050.0, 1e-9);
  EXPECT_NEAR(axis->centre.x(), -0.3, 1e-9);
  EXPECT_NEAR(axis->centre.y(), 1.75 - 0.05, 1e-9);
}

}  // namespace
}  // namespace tmls::analysis

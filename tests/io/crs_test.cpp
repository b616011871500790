#include "tmls/io/crs.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <proj.h>

#include <fmt/format.h>

#include <cmath>

#include "io_test_util.hpp"
#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/io/survey_crs.hpp"

namespace tmls {
namespace {

using ::testing::HasSubstr;
using test::RecordingFeedback;
using ::testing::StartsWith;

// PROJ's own proj_factors() on the projected CRS (an independent path from
// Crs::factors_at's differences), at longitude/latitude in degrees.
PJ_FACTORS proj_factors_at(const char* definition, double lon_deg, double lat_deg) {
  PJ_CONTEXT* ctx = proj_context_create();
  PJ* crs = proj_create(ctx, definition);
  const PJ_FACTORS f = proj_factors(crs, proj_coord(deg_to_rad(lon_deg), deg_to_rad(lat_deg), 0.0, 0.0));
  proj_destroy(crs);
  proj_context_destroy(ctx);
  return f;
}

TEST(Crs, Utm50NameWktAndFactorsAgreeWithProjFactors) {
  const Crs crs = Crs::resolve("EPSG:32650", "survey.toml");
  EXPECT_EQ(crs.name(), "WGS 84 / UTM zone 50N");
  EXPECT_EQ(crs.geographic_name(), "WGS 84");
  EXPECT_THAT(crs.wkt1(), StartsWith("PROJCS[\"WGS 84 / UTM zone 50N\",GEOGCS[\"WGS 84\""));
  EXPECT_THAT(crs.wkt1(), HasSubstr("AUTHORITY[\"EPSG\",\"32650\"]"));
  EXPECT_EQ(crs.wkt1().find('\n'), std::string::npos);
  // 118 E 40 N: one degree east of the central meridian, gamma ~ 1 deg x sin 40.
  double e = 0.0, n = 0.0;
  crs.to_grid({deg_to_rad(40.0), deg_to_rad(118.0)}, e, n);
  const GridFactors f = crs.factors_at(e, n);
  const PJ_FACTORS ref = proj_factors_at("EPSG:32650", 118.0, 40.0);
  EXPECT_NEAR(f.convergence_rad, ref.meridian_convergence, 1e-9);
  EXPECT_NEAR(f.scale_factor, ref.parallel_scale, 1e-9);
  EXPECT_NEAR(rad_to_deg(f.convergence_rad), 0.6428, 1e-3);  // east of the meridian: positive
  const GeographicPoint back = crs.to_geographic(e, n);
  EXPECT_NEAR(rad_to_deg(back.latitude_rad), 40.0, 1e-10);
  EXPECT_NEAR(rad_to_deg(back.longitude_rad), 118.0, 1e-10);
  // West of the meridian the sign turns.
  crs.to_grid({deg_to_rad(40.0), deg_to_rad(115.0)}, e, n);
  EXPECT_NEAR(crs.factors_at(e, n).convergence_rad, proj_factors_at("EPSG:32650", 115.0, 40.0).meridian_convergence,
              1e-9);
}

TEST(Crs, GaussKrugerWithNorthingFirstAxes) {
  // CGCS2000 3-degree Gauss-Krueger CM 114E: axes northing, easting in the CRS; the
  // survey's East/North stay East/North.
  const Crs crs = Crs::resolve("EPSG:4547", "survey.toml");
  double e = 0.0, n = 0.0;
  crs.to_grid({deg_to_rad(30.5), deg_to_rad(114.3)}, e, n);
  EXPECT_NEAR(e, 500000.0 + 28800.0, 600.0);  // 0.3 deg east of the meridian at 30.5 N
  EXPECT_NEAR(n, 3375000.0, 10000.0);
  const GridFactors f = crs.factors_at(e, n);
  // Series for a transverse Mercator: gamma = dl sin(phi) (1 + ...), k = 1 + (dl cos phi)^2 / 2.
  const double dl = deg_to_rad(0.3), phi = deg_to_rad(30.5);
  EXPECT_NEAR(f.convergence_rad, dl * std::sin(phi), 1e-6);
  EXPECT_NEAR(f.scale_factor, 1.0 + 0.5 * std::pow(dl * std::cos(phi), 2), 1e-7);
}

TEST(Crs, WktAndProjStringForms) {
  const Crs utm = Crs::resolve("EPSG:32650", "survey.toml");
  const Crs from_wkt = Crs::resolve(utm.wkt1(), "survey.toml");
  EXPECT_EQ(from_wkt.name(), "WGS 84 / UTM zone 50N");
  const Crs from_proj = Crs::resolve("+proj=utm +zone=50 +datum=WGS84 +units=m +no_defs", "survey.toml");
  double e1, n1, e2, n2;
  utm.to_grid({0.7, 2.05}, e1, n1);
  from_proj.to_grid({0.7, 2.05}, e2, n2);
  EXPECT_NEAR(e1, e2, 1e-6);
  EXPECT_NEAR(n1, n2, 1e-6);
  EXPECT_THAT(from_proj.wkt1(), StartsWith("PROJCS["));
  const Crs compound = Crs::resolve("EPSG:32650+5773", "survey.toml");
  EXPECT_THAT(compound.wkt1(), StartsWith("COMPD_CS["));
}

TEST(Crs, UnknownOrNotProjectedIsAnInputError) {
  EXPECT_INPUT_ERROR(Crs::resolve("EPSG:99999", "s.toml"), "s.toml", "PROJ does not know the CRS \"EPSG:99999\"");
  EXPECT_INPUT_ERROR(Crs::resolve("foo", "s.toml"), "\"foo\" is not a CRS");
  EXPECT_INPUT_ERROR(Crs::resolve("+proj=nonsense", "s.toml"), "PROJ does not know");
  EXPECT_INPUT_ERROR(Crs::resolve("PROJCS[\"broken\"", "s.toml"), "cannot read the WKT");
  EXPECT_INPUT_ERROR(Crs::resolve("EPSG:4326", "s.toml"), "is not a projected CRS");
  try {
    Crs::resolve("EPSG:99999", "s.toml");
  } catch (const InputError& e) {
    EXPECT_EQ(e.column(), "crs");
  }
}

// A survey at 118 E 40 N in UTM 50N: the factors come from PROJ when survey.toml has
// none, and a given value that differs is kept with a warning naming both.
TEST(SurveyCrs, FactorsFromProjAtTheTargetsOrAWarning) {
  test::ScratchDir dir;
  const Crs utm = Crs::resolve("EPSG:32650", "x");
  double e = 0.0, n = 0.0;
  utm.to_grid({deg_to_rad(40.0), deg_to_rad(118.0)}, e, n);
  test::write_text(dir / "targets.csv", fmt::format("id,east_m,north_m,height_m,role\nA,{:.3f},{:.3f},50,control\n"
                                                    "B,{:.3f},{:.3f},51,control\n",
                                                    e - 100.0, n, e + 100.0, n));
  const std::string files = "[files]\nimu = \"imu.csv\"\nodometer = \"o.csv\"\nscan = [\"a.las\"]\ntargets = \"targets.csv\"\n[calibration]\n";
  const GridFactors f = utm.factors_at(e, n);
  {
    test::write_text(dir / "survey.toml", "[survey]\ncrs = \"EPSG:32650\"\n" + files);
    RecordingFeedback fb;
    const SurveyConfig c = read_survey_config(dir.path(), fb);
    for (const std::string& w : fb.warnings) EXPECT_EQ(w.find("grid_"), std::string::npos) << w;
    EXPECT_NEAR(c.survey.grid_convergence_rad, f.convergence_rad, 1e-9);  // targets.csv rounds to 1 mm
    EXPECT_NEAR(rad_to_deg(c.survey.grid_convergence_rad), 0.6428, 1e-3);
    EXPECT_NEAR(c.survey.grid_scale_factor, f.scale_factor, 1e-9);
    EXPECT_FALSE(c.survey.grid_convergence_given);
  }
  {
    test::write_text(dir / "survey.toml", "[survey]\ncrs = \"EPSG:32650\"\ngrid_convergence_deg = 0.5\n"
                                          "grid_scale_factor = 0.99969\n" + files);
    RecordingFeedback fb;
    const SurveyConfig c = read_survey_config(dir.path(), fb);
    std::vector<std::string> grid;  // the scale agrees within 1e-6, the convergence does not
    for (const std::string& w : fb.warnings) {
      if (w.find("grid_") != std::string::npos) grid.push_back(w);
    }
    ASSERT_EQ(grid.size(), 1u);
    EXPECT_THAT(grid[0], HasSubstr("grid_convergence_deg = 0.500000 in survey.toml, PROJ gives 0.64"));
    EXPECT_NEAR(rad_to_deg(c.survey.grid_convergence_rad), 0.5, 1e-12);  // the given value is used
  }
  test::write_text(dir / "survey.toml", "[survey]\ncrs = \"EPSG:99999\"\n" + files);
  EXPECT_INPUT_ERROR(read_survey_config(dir.path()), "survey.toml", "crs", "PROJ does not know");
}

}  // namespace
}  // namespace tmls

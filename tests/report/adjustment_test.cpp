// The adjustment statistics in the report page and the verdict rule
// (adjustment_section.hpp, docs/report.md "Adjustment statistics"), on the fixture's
// output folder with report.json's "adjustment" written as tmls process writes it.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "fixture.hpp"
#include "tmls/report/adjustment_section.hpp"
#include "tmls/report/html_report.hpp"

namespace fs = std::filesystem;
using namespace tmls::report;
using Json = nlohmann::json;

namespace {

using fixture::slurp;
fs::path adjustment_dir(const std::string& name) { return fixture::fresh_dir("test-report-adjustment", name); }

// Controls T1..T5 of the fixture at its chainages (260 m survey), residuals given in mm.
Json control(const std::string& id, double chainage_m, double heading_change_deg, double along_mm, double lateral_mm,
             double vertical_mm, double normalised, bool rejected) {
  return {{"id", id},
          {"time_s", 1012.0 + chainage_m},
          {"chainage_m", chainage_m},
          {"distance_m", chainage_m},
          {"heading_change_rad", tmls::deg_to_rad(heading_change_deg)},
          {"along_m", along_mm / 1000.0},
          {"lateral_m", lateral_mm / 1000.0},
          {"vertical_m", vertical_mm / 1000.0},
          {"normalised", normalised},
          {"chi_square", normalised * normalised * 3.0},
          {"dof", 3},
          {"rejected", rejected}};
}

Json quantity(bool estimated, double declared, double value, double sigma) {
  return {{"estimated", estimated}, {"declared", declared}, {"value", value}, {"sigma", sigma},
          {"significant", estimated && std::abs(value - declared) > 3.0 * sigma}};
}

// A healthy adjustment: s0^2 inside its bound, sigmas scaled, nothing bad.
Json healthy() {
  return {{"available", true},
          {"variance_factor", 1.21},
          {"degrees_of_freedom", 9},
          {"probability", 0.95},
          {"variance_factor_lower", 0.30},
          {"variance_factor_upper", 2.11},
          {"variance_factor_in_bounds", true},
          {"sigmas_scaled", true},
          {"sigma_scale", 1.1},
          {"controls", Json::array({control("T1", 10.4, 0.0, 0.4, -0.3, 0.2, 0.4, false),
                                    control("T2", 78.0, 0.0, -0.6, 0.5, -0.1, 0.6, false),
                                    control("T3", 143.0, 9.0, 41.0, -12.0, 8.0, 9.3, true),
                                    control("T4", 182.0, 14.3, 0.8, 0.2, 0.4, 0.7, false),
                                    control("T5", 249.6, 14.3, -0.5, -0.4, 0.1, 0.5, false)})},
          {"calibration",
           {{"odometer_lever_arm_y_m", quantity(true, 0.75, 0.7462, 0.004)},
            {"odometer_time_offset_s", quantity(true, 0.0, 0.0213, 0.003)},
            {"scanner_time_offset_s", quantity(false, 0.25, 0.25, 0.0)}}},
          {"steps", Json::array({{{"kind", "odometer_slip"}, {"time_s", 32.14}, {"chainage_m", 0.2}, {"size_m", 0.0275}, {"sigma_m", 0.00016}},
                                 {{"kind", "wheel_slip"}, {"time_s", 40.2}, {"chainage_m", 17.5}, {"size_m", 0.0121}, {"sigma_m", 0.0015}},
                                 {{"kind", "heading_step"}, {"time_s", 160.0}, {"chainage_m", 130.0}, {"size_deg", 0.1003}, {"sigma_deg", 0.0021}}})},
          {"findings", Json::array({{{"cause", "gross_error"}, {"bad", false}, {"words", "control T3 is 41 mm off along the track: a gross error"}}})},
          {"good", true}};
}

void set_adjustment(const fs::path& dir, const Json& adjustment) {
  Json report = Json::parse(slurp(dir / "report.json"));
  report["adjustment"] = adjustment;
  std::ofstream(dir / "report.json", std::ios::binary) << report.dump(2);
}

// Marks more controls as rejected in targets.csv (the fixture rejects T3 only).
void reject_in_targets_csv(const fs::path& dir, const std::vector<std::string>& ids) {
  std::string csv = slurp(dir / "targets.csv");
  for (const std::string& id : ids) {
    const std::string from = "\n" + id + ",control,used,", to = "\n" + id + ",control,rejected,";
    const std::size_t at = csv.find(from);
    ASSERT_NE(at, std::string::npos) << id;
    csv.replace(at, from.size(), to);
  }
  std::ofstream(dir / "targets.csv", std::ios::binary) << csv;
}

fs::path fixture_folder(const std::string& name) {
  const fs::path dir = adjustment_dir(name);
  tmls::report::fixture::FixtureOptions o;
  o.cloud = false;
  tmls::report::fixture::write_fixture_output(dir, o);
  return dir;
}

ReportOptions no_cloud() {
  ReportOptions o;
  o.read_cloud = false;
  return o;
}

}  // namespace

TEST(ReportAdjustment, TheSectionShowsTheVarianceFactorResidualsCalibrationStepsAndScaling) {
  const fs::path dir = fixture_folder("healthy");
  set_adjustment(dir, healthy());
  const ReportStats stats = write_html_report(dir, no_cloud());
  EXPECT_EQ(stats.verdict, "GOOD");  // one rejected control is a gross error, not a model error
  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("s<sub>0</sub>&sup2; = <b>1.21</b> with 9 degrees of freedom; its 95 % chi-square bound is [0.30, 2.11]: "
                      "<b>inside"),
            std::string::npos);
  EXPECT_NE(html.find("The sigmas in trajectory.csv are <b>scaled</b> by &radic;s<sub>0</sub>&sup2; = 1.10."), std::string::npos);
  // The summary says it too.
  EXPECT_NE(html.find("<li>the sigmas in trajectory.csv are scaled by &radic;s<sub>0</sub>&sup2; = 1.10"), std::string::npos);
  // Every control with its normalised residual; the rejected one marked.
  EXPECT_NE(html.find("<tr class=\"\"><td class=\"l\">T1</td><td>K0+010.400</td><td>0.4</td><td>-0.3</td><td>0.2</td><td>0.40</td>"),
            std::string::npos);
  EXPECT_NE(html.find("<tr class=\"rejected\"><td class=\"l\">T3</td><td>K0+143.000</td><td>41.0</td><td>-12.0</td><td>8.0</td>"
                      "<td>9.30</td><td>&ndash;</td><td>&ndash;</td><td>&ndash;</td><td class=\"l\">rejected</td>"),
            std::string::npos);
  // Calibration from the data: lever arm agrees, odometer offset differs by > 3 sigma, scanner not observable.
  EXPECT_NE(html.find("<td class=\"l\">odometer lever arm y (mm)</td><td>750.0</td><td>746.2</td><td>4.0</td><td>-3.8</td>"
                      "<td class=\"l\">agrees with the declared value</td>"),
            std::string::npos);
  EXPECT_NE(html.find("<tr class=\"rejected\"><td class=\"l\">odometer time offset (ms)</td><td>0.0</td><td>21.3</td><td>3.0</td>"),
            std::string::npos);
  EXPECT_NE(html.find("scanner time offset (ms)</td><td>250.0</td><td>&ndash;</td>"), std::string::npos);
  // Steps with time and chainage.
  EXPECT_NE(html.find("<td class=\"l\">wheel slip (along-track)</td><td>40.20</td><td>K0+017.500</td><td>12.1 mm</td><td>1.5 mm</td>"),
            std::string::npos);
  EXPECT_NE(html.find("<td class=\"l\">wheel slip (in the odometer)</td><td>32.14</td><td>K0+000.200</td><td>27.5 mm</td>"),
            std::string::npos);
  EXPECT_NE(html.find("<td class=\"l\">INS heading step</td><td>160.00</td><td>K0+130.000</td><td>0.1003&deg;</td>"), std::string::npos);
  EXPECT_NE(html.find("<li class=\"ok\"><b>gross_error</b>: control T3 is 41 mm off"), std::string::npos);
}

// A control the others cannot check: its minimal detectable biases in the table, marked
// unchecked, and the section it leaves unchecked under the verdict (which stays GOOD).
TEST(ReportAdjustment, AnUncheckedEndControlIsMarkedAndItsSectionNamedUnderTheVerdict) {
  const fs::path dir = fixture_folder("unchecked");
  Json a = healthy();
  a["detection_power"] = 0.8;
  a["mdb_limit_m"] = 0.03;
  a["controls"][3]["mdb_along_m"] = 0.021;
  a["controls"][3]["mdb_lateral_m"] = 0.024;
  a["controls"][3]["mdb_vertical_m"] = 0.007;
  a["controls"][3]["checked"] = true;
  a["controls"][4]["mdb_along_m"] = 0.046;
  a["controls"][4]["mdb_lateral_m"] = 0.081;
  a["controls"][4]["mdb_vertical_m"] = 0.010;
  a["controls"][4]["checked"] = false;
  a["unchecked"] = Json::array({{{"at", "end"}, {"checked_control", "T4"}, {"chainage_m", 182.0}, {"controls", {"T5"}}}});
  const std::string words = "the run after control T4 (chainage 182.0 m), the last one the others check to 30 mm, is "
                            "unchecked: it rests on T5 (lateral 81 mm, along-track 46 mm)";
  a["findings"].push_back({{"cause", "unchecked_controls"}, {"bad", false}, {"words", words}});
  set_adjustment(dir, a);
  EXPECT_EQ(write_html_report(dir, no_cloud()).verdict, "GOOD");
  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("<td class=\"l\">T4</td><td>K0+182.000</td><td>0.8</td><td>0.2</td><td>0.4</td><td>0.70</td><td>21.0</td>"
                      "<td>24.0</td><td>7.0</td><td class=\"l\">used</td>"),
            std::string::npos);
  EXPECT_NE(html.find("<td class=\"l\">T5</td><td>K0+249.600</td><td>-0.5</td><td>-0.4</td><td>0.1</td><td>0.50</td><td>46.0</td>"
                      "<td>81.0</td><td>10.0</td><td class=\"l\">used, unchecked</td>"),
            std::string::npos);
  EXPECT_NE(html.find("with 80 % probability; unchecked = an MDB above 30.0 mm"), std::string::npos);
  EXPECT_NE(html.find("<li>" + words + "</li>"), std::string::npos);
  EXPECT_NE(html.find("<li class=\"ok\"><b>unchecked_controls</b>: " + words), std::string::npos);
}

TEST(ReportAdjustment, UnscaledSigmasAndAVarianceFactorAboveItsBoundAreSaidSo) {
  const fs::path dir = fixture_folder("unscaled");
  Json a = healthy();
  a["sigmas_scaled"] = false;
  a["sigma_scale"] = 1.0;
  a["variance_factor"] = 4.8;
  a["variance_factor_in_bounds"] = false;
  set_adjustment(dir, a);
  write_html_report(dir, no_cloud());
  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("<b>above, the controls disagree with the model"), std::string::npos);
  EXPECT_NE(html.find("are the a-priori ones (not scaled by the variance factor)"), std::string::npos);
  EXPECT_EQ(html.find("sigmas in trajectory.csv are scaled"), std::string::npos);
}

TEST(ReportAdjustment, ABadFindingIsNotGoodWithItsCauseInWords) {
  const fs::path dir = fixture_folder("finding");
  Json a = healthy();
  a["findings"] = Json::array({{{"cause", "odometer_scale"}, {"bad", true},
                                {"words", "the along-track residuals grow with distance: odometer scale"}},
                               {{"cause", "variance_factor"}, {"bad", true}, {"words", "s0^2 = 4.8 is above its bound"}}});
  a["good"] = false;
  set_adjustment(dir, a);
  const ReportStats stats = write_html_report(dir, no_cloud());
  EXPECT_EQ(stats.verdict, "NOT GOOD");  // although every check target is within tolerance
  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("<b>NOT GOOD</b>the adjustment does not fit its controls: the along-track residuals grow with distance: "
                      "odometer scale</div>"),
            std::string::npos);
  EXPECT_NE(html.find("<li>s0^2 = 4.8 is above its bound</li>"), std::string::npos);
  EXPECT_NE(html.find("<li class=\"bad\"><b>odometer_scale</b>"), std::string::npos);
}

TEST(ReportAdjustment, SeveralRejectedControlsAreAModelErrorWithTheCauseNotAListOfGrossErrors) {
  const fs::path dir = fixture_folder("several");
  reject_in_targets_csv(dir, {"T4", "T5"});
  // The adjustment names the cause (nav::assess_adjustment): the line gives it after the
  // count, and the further findings go below it.
  Json a = healthy();
  a["findings"] = Json::array({{{"cause", "odometer_lever_arm"}, {"bad", true},
                                {"words", "3 controls rejected: the along-track residuals follow the heading change"}},
                               {{"cause", "variance_factor"}, {"bad", true}, {"words", "s0^2 = 6.1 is above its bound"}}});
  a["controls"] = Json::array({control("T1", 10.4, 0.0, 0.5, 0.2, 0.1, 0.3, false),
                               control("T2", 78.0, 0.0, -0.4, 0.1, 0.2, 0.2, false),
                               control("T3", 143.0, 9.0, -118.0, 0.3, 0.4, 9.0, true),
                               control("T4", 182.0, 14.3, -187.0, -0.2, 0.1, 11.0, true),
                               control("T5", 249.6, 14.3, -188.0, 0.4, -0.3, 11.2, true)});
  set_adjustment(dir, a);
  const ReportStats stats = write_html_report(dir, no_cloud());
  EXPECT_EQ(stats.verdict, "NOT GOOD");
  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("<b>NOT GOOD</b>3 controls rejected at once (T3, T4, T5): that points to a model error, not 3 gross errors; "
                      "likely cause: 3 controls rejected: the along-track residuals follow the heading change"),
            std::string::npos);
  EXPECT_NE(html.find("<li>s0^2 = 6.1 is above its bound</li>"), std::string::npos);
  // A report.json that names no cause: still NOT GOOD, and the line says what to check.
  a["findings"] = Json::array();
  set_adjustment(dir, a);
  EXPECT_EQ(write_html_report(dir, no_cloud()).verdict, "NOT GOOD");
  EXPECT_NE(slurp(dir / "report.html").find("the residuals do not tell its cause: check [calibration] odometer_lever_arm_m"),
            std::string::npos);
}

TEST(ReportAdjustment, WithoutStatisticsThePageSaysSoAndTheVerdictIsUnchanged) {
  const fs::path dir = fixture_folder("none");
  EXPECT_EQ(write_html_report(dir, no_cloud()).verdict, "GOOD");
  EXPECT_NE(slurp(dir / "report.html").find("report.json holds no adjustment statistics."), std::string::npos);
  Json a = {{"available", false}, {"findings", Json::array()}};
  set_adjustment(dir, a);
  EXPECT_EQ(write_html_report(dir, no_cloud()).verdict, "GOOD");
  EXPECT_NE(slurp(dir / "report.html").find("with fewer than two controls there is no redundancy"), std::string::npos);
}

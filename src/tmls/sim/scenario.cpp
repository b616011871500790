// Built-in scenarios and the scenario TOML file (docs/simulator.md).
#include <fmt/format.h>

#include <cmath>
#include <set>
#include <string>
#include <toml++/toml.h>

#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"
#include "tmls/sim/simulator.hpp"

namespace tmls::sim {
namespace {

using Kind = HorizontalElement::Kind;

HorizontalElement straight(double length_m) { return {Kind::Straight, length_m}; }
HorizontalElement spiral(double length_m) { return {Kind::Spiral, length_m}; }
HorizontalElement arc(double length_m, double radius_m, int direction, double cant_m) {
  return {Kind::Arc, length_m, radius_m, direction, cant_m};
}

void add_target(ScenarioConfig& c, std::string id, double chainage_m, TargetSide side, bool control,
                double height_m = 1.6) {
  c.targets.push_back({std::move(id), chainage_m, side, height_m, control});
}

ScenarioConfig paper_260m() {
  // Like the paper's Beijing test track (Han 2022 section 4): about 260 m, straight then curve.
  ScenarioConfig c;
  c.name = "paper-260m";
  c.cruise_speed_m_s = 1.0;
  c.scan_profiles_per_s = 55.0;
  c.scan_points_per_profile = 10000;
  c.alignment.horizontal = {straight(125.0), spiral(40.0), arc(130.0, 450.0, -1, 0.080)};
  c.alignment.start_grade = 0.002;
  c.alignment.vertical = {{150.0, -0.004, 5000.0}};
  c.motion.travel_length_m = 260.0;
  // 4 control targets, check targets between them (sides alternate).
  add_target(c, "C1", 5.0, TargetSide::Left, true);
  add_target(c, "K1", 45.0, TargetSide::Right, false);
  add_target(c, "K2", 90.0, TargetSide::Left, false);
  add_target(c, "C2", 90.0, TargetSide::Right, true);
  add_target(c, "K3", 130.0, TargetSide::Left, false);
  add_target(c, "C3", 175.0, TargetSide::Left, true);
  add_target(c, "K4", 215.0, TargetSide::Right, false);
  add_target(c, "C4", 255.0, TargetSide::Right, true);
  return c;
}

void pairs_and_checks(ScenarioConfig& c, double length_m, double pair_spacing_m) {
  int k = 0;
  for (double ch = 0.0; ch <= length_m - 5.0 + 1e-9; ch += pair_spacing_m, ++k) {
    const double at = std::max(ch, 5.0);
    add_target(c, fmt::format("C{:03d}L", k), at, TargetSide::Left, true);
    add_target(c, fmt::format("C{:03d}R", k), at, TargetSide::Right, true);
    const double mid = ch + 0.5 * pair_spacing_m;
    if (mid < length_m - 5.0) {
      add_target(c, fmt::format("K{:03d}", k), mid, k % 2 == 0 ? TargetSide::Left : TargetSide::Right, false);
    }
  }
}

ScenarioConfig metro_2km() {
  ScenarioConfig c;
  c.name = "metro-2km";
  c.cruise_speed_m_s = 1.0;
  c.scan_profiles_per_s = 20.0;
  c.scan_points_per_profile = 5000;
  c.alignment.horizontal = {straight(200.0), spiral(60.0),  arc(250.0, 350.0, 1, 0.110), spiral(60.0),
                            straight(300.0), spiral(50.0),  arc(300.0, 600.0, -1, 0.060), spiral(50.0),
                            straight(250.0), spiral(40.0),  arc(200.0, 800.0, 1, 0.040), spiral(40.0),
                            straight(300.0)};
  c.alignment.start_grade = 0.0;
  c.alignment.vertical = {{300.0, -0.028, 5000.0}, {900.0, 0.025, 4000.0}, {1500.0, 0.003, 5000.0}};
  c.motion.travel_length_m = 2000.0;
  pairs_and_checks(c, 2000.0, 150.0);
  return c;
}

ScenarioConfig long_10km() {
  ScenarioConfig c;
  c.name = "long-10km";
  c.cruise_speed_m_s = 1.5;
  c.scan_profiles_per_s = 10.0;
  c.scan_points_per_profile = 5000;
  c.truth.trajectory_interval_s = 0.005;  // 1 ms would be 1 GB; linear interpolation stays below 0.01 mm
  const HorizontalElement block[] = {straight(400.0), spiral(60.0), arc(300.0, 500.0, 1, 0.090), spiral(60.0),
                                     straight(350.0), spiral(50.0), arc(250.0, 700.0, -1, 0.060), spiral(50.0)};
  double length = 0.0;
  while (length < 10050.0) {
    for (const auto& e : block) {
      c.alignment.horizontal.push_back(e);
      length += e.length_m;
    }
  }
  const double grades[] = {-0.02, 0.015, 0.028, -0.01, 0.0, -0.025, 0.012};
  for (int k = 0; k < 14; ++k) c.alignment.vertical.push_back({600.0 + 700.0 * k, grades[k % 7], 5000.0});
  c.motion.travel_length_m = 10000.0;
  pairs_and_checks(c, 10000.0, 300.0);
  return c;
}

// ---- scenario TOML -----------------------------------------------------------
class Section {
 public:
  Section(const toml::table& table, std::string name, const std::filesystem::path& file)
      : table_(table), name_(std::move(name)), file_(file) {}
  ~Section() = default;

  [[noreturn]] void fail(const toml::node& node, const std::string& key, const std::string& message) const {
    throw InputError(file_.string(), node.source().begin.line, full(key), message);
  }
  std::string full(const std::string& key) const { return name_.empty() ? key : name_ + "." + key; }

  const toml::node* get(const std::string& key) {
    used_.insert(key);
    return table_.get(key);
  }
  void number(const std::string& key, double& out, double scale = 1.0) {
    const toml::node* n = get(key);
    if (!n) return;
    const auto v = n->value<double>();  // integers convert too
    if (!v || !std::isfinite(*v)) fail(*n, key, "expected a number");
    out = *v * scale;
  }
  void optional_number(const std::string& key, std::optional<double>& out, double scale = 1.0) {
    const toml::node* n = get(key);
    if (!n) return;
    double v = 0.0;
    number(key, v, scale);
    out = v;
  }
  void integer(const std::string& key, int& out) {
    const toml::node* n = get(key);
    if (!n) return;
    const auto v = n->value<std::int64_t>();
    if (!v || !n->is_integer()) fail(*n, key, "expected an integer");
    out = static_cast<int>(*v);
  }
  void boolean(const std::string& key, bool& out) {
    const toml::node* n = get(key);
    if (!n) return;
    if (!n->is_boolean()) fail(*n, key, "expected true or false");
    out = *n->value<bool>();
  }
  void text(const std::string& key, std::string& out) {
    const toml::node* n = get(key);
    if (!n) return;
    if (!n->is_string()) fail(*n, key, "expected a string");
    out = *n->value<std::string>();
  }
  void vec3(const std::string& key, Vec3& out, double scale = 1.0) {
    const toml::node* n = get(key);
    if (!n) return;
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) fail(*n, key, "expected an array of 3 numbers");
    for (std::size_t k = 0; k < 3; ++k) {
      const auto v = (*a)[k].value<double>();
      if (!v) fail(*n, key, "expected an array of 3 numbers");
      out[static_cast<Eigen::Index>(k)] = *v * scale;
    }
  }
  // [roll, pitch, heading] in degrees (SPEC 2 order).
  void angles(const std::string& key, MountingAngles& out) {
    Vec3 v(out.roll, out.pitch, out.heading);
    vec3(key, v, deg_to_rad(1.0));
    out = {v.x(), v.y(), v.z()};
  }
  void side(const std::string& key, TargetSide& out) {
    std::string s;
    text(key, s);
    if (s.empty()) return;
    if (s == "left") {
      out = TargetSide::Left;
    } else if (s == "right") {
      out = TargetSide::Right;
    } else {
      fail(*table_.get(key), key, "expected \"left\" or \"right\"");
    }
  }
  const toml::array* array_of_tables(const std::string& key) {
    const toml::node* n = get(key);
    if (!n) return nullptr;
    const toml::array* a = n->as_array();
    if (!a || !a->is_array_of_tables()) fail(*n, key, "expected an array of tables ([[" + full(key) + "]])");
    return a;
  }
  // Unknown keys are errors: a misspelt key would otherwise be silently ignored.
  void finish() const {
    for (const auto& [k, node] : table_) {
      const std::string key(k.str());
      if (!used_.count(key)) fail(node, key, "unknown key");
    }
  }

 private:
  const toml::table& table_;
  std::string name_;
  const std::filesystem::path& file_;
  std::set<std::string> used_;
};

const toml::table* subtable(Section& root, const toml::table& doc, const std::string& key) {
  const toml::node* n = root.get(key);
  if (!n) return nullptr;
  if (!n->is_table()) root.fail(*n, key, "expected a table [" + key + "]");
  (void)doc;
  return n->as_table();
}

}  // namespace

ScenarioConfig make_scenario(std::string_view name, std::uint64_t seed) {
  ScenarioConfig c;
  if (name == "paper-260m") {
    c = paper_260m();
  } else if (name == "metro-2km") {
    c = metro_2km();
  } else if (name == "long-10km") {
    c = long_10km();
  } else {
    throw InputError(fmt::format("unknown scenario \"{}\" (paper-260m, metro-2km, long-10km)", name));
  }
  // Every built-in scenario runs the realistic trolley; [trolley] model = "ideal" (or
  // scenarios/ideal-trolley.toml) gives the ideal one.
  set_trolley_model(c, TrolleyModel::Realistic);
  c.seed = seed;
  return c;
}

void apply_scenario_file(ScenarioConfig& c, const std::filesystem::path& path) {
  toml::table doc;
  try {
    doc = toml::parse_file(path.string());
  } catch (const toml::parse_error& e) {
    throw InputError(path.string(), e.source().begin.line, "", std::string(e.description()));
  }
  const double deg = deg_to_rad(1.0);
  Section root(doc, "", path);

  if (const toml::table* t = subtable(root, doc, "scenario")) {
    Section s(*t, "scenario", path);
    if (const toml::node* n = s.get("base")) {
      // base = "metro-2km": start from a built-in scenario, then apply the rest.
      const auto base = n->value<std::string>();
      if (!base) s.fail(*n, "base", "expected a scenario name");
      const std::uint64_t seed = c.seed;
      try {
        c = make_scenario(*base, seed);
      } catch (const InputError& e) {
        s.fail(*n, "base", e.message());
      }
    }
    s.text("name", c.name);
    if (const toml::node* n = s.get("seed")) {
      const auto v = n->value<std::int64_t>();
      if (!v || *v < 0) s.fail(*n, "seed", "expected a non-negative integer");
      c.seed = static_cast<std::uint64_t>(*v);
    }
    s.number("cruise_speed_m_s", c.cruise_speed_m_s);
    s.number("scan_profiles_per_s", c.scan_profiles_per_s);
    s.integer("scan_points_per_profile", c.scan_points_per_profile);
    s.boolean("write_scan", c.write_scan);
    s.boolean("write_target_observations", c.write_target_observations);
    s.boolean("write_calibration_files", c.write_calibration_files);
    s.finish();
  }
  if (const toml::table* t = subtable(root, doc, "survey")) {
    Section s(*t, "survey", path);
    s.text("crs", c.survey.crs);
    s.number("start_chainage_m", c.survey.start_chainage_m);
    s.integer("chainage_direction", c.survey.chainage_direction);
    s.number("grid_convergence_deg", c.survey.grid_convergence_rad, deg);
    s.number("grid_scale_factor", c.survey.grid_scale_factor);
    s.finish();
  }
  if (const toml::table* t = subtable(root, doc, "alignment")) {
    Section s(*t, "alignment", path);
    AlignmentConfig& a = c.alignment;
    s.vec3("start_position_m", a.start_position_nav);
    s.number("start_heading_deg", a.start_heading_rad, deg);
    s.number("start_grade", a.start_grade);
    s.number("rail_head_distance_m", a.rail_head_distance_m);
    if (const toml::array* arr = s.array_of_tables("horizontal")) {
      a.horizontal.clear();
      for (std::size_t i = 0; i < arr->size(); ++i) {
        const toml::table& et = *(*arr)[i].as_table();
        Section e(et, fmt::format("alignment.horizontal[{}]", i + 1), path);
        HorizontalElement h;
        std::string type;
        e.text("type", type);
        if (type == "straight") {
          h.kind = Kind::Straight;
        } else if (type == "spiral") {
          h.kind = Kind::Spiral;
        } else if (type == "arc") {
          h.kind = Kind::Arc;
        } else {
          throw InputError(path.string(), et.source().begin.line, e.full("type"),
                           "expected \"straight\", \"spiral\" or \"arc\"");
        }
        e.number("length_m", h.length_m);
        e.number("radius_m", h.radius_m);
        e.number("cant_m", h.cant_m);
        TargetSide dir = TargetSide::Right;
        e.side("direction", dir);
        h.direction = dir == TargetSide::Left ? -1 : 1;
        e.finish();
        a.horizontal.push_back(h);
      }
    }
    if (const toml::array* arr = s.array_of_tables("vertical")) {
      a.vertical.clear();
      for (std::size_t i = 0; i < arr->size(); ++i) {
        Section e(*(*arr)[i].as_table(), fmt::format("alignment.vertical[{}]", i + 1), path);
        GradeChange g;
        e.number("distance_m", g.distance_m);
        e.number("grade", g.grade);
        e.number("vertical_radius_m", g.vertical_radius_m);
        e.finish();
        a.vertical.push_back(g);
      }
    }
    if (const toml::node* n = s.get("limits")) {
      if (!n->is_table()) s.fail(*n, "limits", "expected a table");
      Section l(*n->as_table(), "alignment.limits", path);
      l.number("min_radius_m", a.limits.min_radius_m);
      l.number("max_grade", a.limits.max_grade);
      l.number("min_vertical_radius_m", a.limits.min_vertical_radius_m);
      l.number("max_cant_m", a.limits.max_cant_m);
      l.finish();
    }
    s.finish();
  }
  if (const toml::table* t = subtable(root, doc, "trolley")) {
    // Before the sensor tables: the preset sets their defaults, their keys then override it.
    Section s(*t, "trolley", path);
    if (const toml::node* n = s.get("model")) {
      std::string model;
      s.text("model", model);
      if (model == "ideal") {
        set_trolley_model(c, TrolleyModel::Ideal);
      } else if (model == "realistic") {
        set_trolley_model(c, TrolleyModel::Realistic);
      } else {
        s.fail(*n, "model", "expected \"ideal\" or \"realistic\"");
      }
    }
    if (const toml::node* n = s.get("odometer_wheel")) {
      std::string wheel;
      s.text("odometer_wheel", wheel);
      const double half_gauge = 0.5 * c.alignment.rail_head_distance_m;
      if (wheel == "left") {
        c.calibration.odometer_lever_arm_body = Vec3(0.0, half_gauge, 0.0);
      } else if (wheel == "right") {
        c.calibration.odometer_lever_arm_body = Vec3(0.0, -half_gauge, 0.0);
      } else if (wheel == "centre") {
        c.calibration.odometer_lever_arm_body = Vec3::Zero();
      } else {
        s.fail(*n, "odometer_wheel", "expected \"left\", \"right\" or \"centre\"");
      }
    }
    s.number("crab_per_curvature_m", c.trolley.crab_per_curvature_m);
    s.number("crab_wander_deg", c.trolley.crab_wander_sigma_rad, deg);
    s.number("crab_wander_correlation_m", c.trolley.crab_wander_correlation_m);
    s.finish();
  }
  if (const toml::table* t = subtable(root, doc, "tunnel")) {
    Section s(*t, "tunnel", path);
    TunnelConfig& u = c.tunnel;
    double diameter = 2.0 * u.inner_radius_m;
    s.number("inner_diameter_m", diameter);
    u.inner_radius_m = 0.5 * diameter;
    s.number("axis_height_m", u.axis_height_m);
    s.number("bed_depth_m", u.bed_depth_m);
    s.number("ring_length_m", u.ring_length_m);
    s.number("joint_width_m", u.joint_width_m);
    s.number("joint_depth_m", u.joint_depth_m);
    s.number("wall_intensity", u.wall_intensity);
    s.number("bed_intensity", u.bed_intensity);
    s.number("joint_intensity", u.joint_intensity);
    s.number("target_intensity", u.target_intensity);
    s.number("intensity_noise", u.intensity_noise);
    if (const toml::array* arr = s.array_of_tables("deformations")) {
      u.deformations.clear();
      for (std::size_t i = 0; i < arr->size(); ++i) {
        Section e(*(*arr)[i].as_table(), fmt::format("tunnel.deformations[{}]", i + 1), path);
        RingDeformation d;
        e.number("from_chainage_m", d.from_chainage_m);
        e.number("to_chainage_m", d.to_chainage_m);
        e.number("amplitude_m", d.amplitude_m);
        e.number("axis_angle_deg", d.axis_angle_rad, deg_to_rad(1.0));
        e.finish();
        u.deformations.push_back(d);
      }
    }
    if (const toml::array* arr = s.array_of_tables("intrusions")) {
      u.intrusions.clear();
      for (std::size_t i = 0; i < arr->size(); ++i) {
        Section e(*(*arr)[i].as_table(), fmt::format("tunnel.intrusions[{}]", i + 1), path);
        Intrusion d;
        e.number("from_chainage_m", d.from_chainage_m);
        e.number("to_chainage_m", d.to_chainage_m);
        e.number("from_angle_deg", d.from_angle_rad, deg_to_rad(1.0));
        e.number("to_angle_deg", d.to_angle_rad, deg_to_rad(1.0));
        e.number("depth_m", d.depth_m);
        e.finish();
        u.intrusions.push_back(d);
      }
    }
    s.finish();
  }
  if (const toml::array* arr = root.array_of_tables("targets")) {
    c.targets.clear();
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const toml::table& tt = *(*arr)[i].as_table();
      Section s(tt, fmt::format("targets[{}]", i + 1), path);
      TargetPlacement p;
      s.text("id", p.id);
      if (p.id.empty()) throw InputError(path.string(), tt.source().begin.line, s.full("id"), "missing id");
      s.number("chainage_m", p.chainage_m);
      s.side("side", p.side);
      s.number("height_m", p.height_m);
      std::string role = "control";
      s.text("role", role);
      if (role != "control" && role != "check") {
        throw InputError(path.string(), tt.source().begin.line, s.full("role"), "expected \"control\" or \"check\"");
      }
      p.control = role == "control";
      s.finish();
      c.targets.push_back(p);
    }
  }
  if (const toml::table* t = subtable(root, doc, "motion")) {
    Section s(*t, "motion", path);
    MotionConfig& m = c.motion;
    s.number("start_distance_m", m.start_distance_m);
    s.number("travel_length_m", m.travel_length_m);
    s.number("static_start_s", m.static_start_s);
    s.number("static_end_s", m.static_end_s);
    s.number("acceleration_m_s2", m.acceleration_m_s2);
    s.number("deceleration_m_s2", m.deceleration_m_s2);
    s.number("speed_variation", m.speed_variation);
    s.number("speed_variation_period_s", m.speed_variation_period_s);
    s.number("vibration_roll_deg", m.vibration_roll_rad, deg);
    s.number("vibration_pitch_deg", m.vibration_pitch_rad, deg);
    s.number("vibration_heading_deg", m.vibration_heading_rad, deg);
    s.number("vibration_vertical_m", m.vibration_vertical_m);
    s.number("vibration_frequency_hz", m.vibration_frequency_hz);
    s.finish();
  }
  if (const toml::table* t = subtable(root, doc, "imu")) {
    Section s(*t, "imu", path);
    ImuConfig& m = c.imu;
    const double deg_per_h = deg / 3600.0, deg_per_sqrt_h = deg / 60.0;
    s.number("rate_hz", m.rate_hz);
    s.number("heading_alignment_deg", m.heading_alignment_sigma_rad, deg);
    s.number("level_alignment_deg", m.level_alignment_sigma_rad, deg);
    s.number("gyro_bias_deg_per_h", m.gyro_bias_sigma_rad_per_s, deg_per_h);
    s.number("angle_random_walk_deg_per_sqrt_h", m.angle_random_walk_rad_per_sqrt_s, deg_per_sqrt_h);
    s.number("scale_factor", m.scale_factor_sigma);
    s.number("output_noise_deg", m.output_noise_rad, deg);
    s.number("jitter_amplitude_deg", m.jitter_amplitude_rad, deg);
    s.number("jitter_frequency_hz", m.jitter_frequency_hz);
    s.number("time_jitter_s", m.time_jitter_s);
    s.optional_number("heading_alignment_error_deg", m.heading_alignment_error_rad, deg);
    s.optional_number("pitch_alignment_error_deg", m.pitch_alignment_error_rad, deg);
    s.optional_number("roll_alignment_error_deg", m.roll_alignment_error_rad, deg);
    if (s.get("gyro_bias_error_deg_per_h")) {
      Vec3 v = Vec3::Zero();
      s.vec3("gyro_bias_error_deg_per_h", v, deg_per_h);
      m.gyro_bias_rad_per_s = v;
    }
    s.number("attitude_wander_deg", m.attitude_wander_sigma_rad, deg);
    s.number("attitude_wander_correlation_s", m.attitude_wander_correlation_s);
    s.number("heading_step_deg", m.heading_step_rad, deg);
    s.number("heading_step_time_s", m.heading_step_time_s);
    if (const toml::array* arr = s.array_of_tables("heading_step")) {
      m.heading_steps.clear();
      for (std::size_t i = 0; i < arr->size(); ++i) {
        Section e(*(*arr)[i].as_table(), fmt::format("imu.heading_step[{}]", i + 1), path);
        ImuHeadingStep step;
        e.number("time_s", step.time_s);
        e.optional_number("chainage_m", step.chainage_m);
        e.number("size_deg", step.size_rad, deg);
        e.finish();
        m.heading_steps.push_back(step);
      }
    }
    s.finish();
  }
  if (const toml::table* t = subtable(root, doc, "odometer")) {
    Section s(*t, "odometer", path);
    OdometerConfig& m = c.odometer;
    s.number("rate_hz", m.rate_hz);
    s.number("scale_error_sigma", m.scale_error_sigma);
    s.optional_number("scale_error", m.scale_error);
    s.number("resolution_m", m.resolution_m);
    s.number("latency_s", m.latency_s);
    s.number("slip_while_accelerating", m.slip_while_accelerating);
    s.number("slip_random_walk_m_per_sqrt_m", m.slip_random_walk_m_per_sqrt_m);
    s.integer("slips_at_start", m.slips_at_start);
    s.integer("slips_at_stop", m.slips_at_stop);
    s.integer("slips_on_wet_rail", m.slips_on_wet_rail);
    s.number("slip_size_min_m", m.slip_size_min_m);
    s.number("slip_size_max_m", m.slip_size_max_m);
    s.number("slip_duration_s", m.slip_duration_s);
    s.number("scale_wander_sigma", m.scale_wander_sigma);
    s.number("scale_wander_correlation_s", m.scale_wander_correlation_s);
    s.number("scale_wear_per_km", m.scale_wear_per_km);
    if (const toml::array* arr = s.array_of_tables("slip")) {
      m.slip_events.clear();
      for (std::size_t i = 0; i < arr->size(); ++i) {
        Section e(*(*arr)[i].as_table(), fmt::format("odometer.slip[{}]", i + 1), path);
        OdometerSlip slip;
        e.number("time_s", slip.time_s);
        e.number("size_m", slip.size_m);
        e.number("duration_s", slip.duration_s);
        e.finish();
        m.slip_events.push_back(slip);
      }
    }
    s.finish();
  }
  if (const toml::table* t = subtable(root, doc, "inclinometer")) {
    Section s(*t, "inclinometer", path);
    InclinometerConfig& m = c.inclinometer;
    s.number("rate_hz", m.rate_hz);
    s.number("noise_deg", m.noise_rad, deg);
    s.number("resolution_deg", m.resolution_rad, deg);
    s.number("lowpass_tau_s", m.lowpass_tau_s);
    s.vec3("lever_arm_m", m.lever_arm_body);
    s.finish();
  }
  if (const toml::table* t = subtable(root, doc, "scanner")) {
    Section s(*t, "scanner", path);
    ScannerConfig& m = c.scanner;
    s.number("field_of_view_deg", m.field_of_view_rad, deg);
    s.number("min_range_m", m.min_range_m);
    s.number("max_range_m", m.max_range_m);
    s.number("range_noise_m", m.range_noise_m);
    s.number("angle_noise_deg", m.angle_noise_rad, deg);
    s.number("record_static_s", m.record_static_s);
    s.number("pick_noise_m", m.pick_noise_m);
    s.finish();
  }
  if (const toml::table* t = subtable(root, doc, "total_station")) {
    Section s(*t, "total_station", path);
    TotalStationConfig& m = c.total_station;
    s.number("range_sigma_m", m.range_sigma_m);
    s.number("range_sigma_ppm", m.range_sigma_ppm);
    s.number("angle_sigma_arcsec", m.angle_sigma_rad, deg / 3600.0);
    s.number("station_distance_m", m.station_distance_m);
    s.number("station_height_m", m.station_height_m);
    s.finish();
  }
  if (const toml::table* t = subtable(root, doc, "reference")) {
    Section s(*t, "reference", path);
    ReferenceConfig& m = c.reference;
    s.boolean("enabled", m.enabled);
    s.number("rate_hz", m.rate_hz);
    s.number("position_sigma_m", m.position_sigma_m);
    s.number("correlation_s", m.correlation_s);
    s.number("attitude_sigma_deg", m.attitude_sigma_rad, deg);
    s.finish();
  }
  if (const toml::table* t = subtable(root, doc, "calibration")) {
    Section s(*t, "calibration", path);
    CalibrationSetup& m = c.calibration;
    s.vec3("scanner_lever_arm_m", m.scanner_lever_arm_body);
    s.angles("scanner_boresight_deg", m.scanner_boresight);
    s.angles("imu_mounting_deg", m.imu_mounting);
    if (s.get("inclinometer_zero_deg")) {
      const toml::node* n = t->get("inclinometer_zero_deg");
      const toml::array* a = n->as_array();
      if (!a || a->size() != 2 || !(*a)[0].value<double>() || !(*a)[1].value<double>()) {
        s.fail(*n, "inclinometer_zero_deg", "expected [roll, pitch] in degrees");
      }
      m.inclinometer_zero_roll_rad = *(*a)[0].value<double>() * deg;
      m.inclinometer_zero_pitch_rad = *(*a)[1].value<double>() * deg;
    }
    s.number("scanner_time_offset_s", m.scanner_time_offset_s);
    s.vec3("prism_lever_arm_m", m.prism_lever_arm_body);
    s.vec3("odometer_lever_arm_m", m.odometer_lever_arm_body);
    s.number("odometer_time_offset_s", m.odometer_time_offset_s);
    if (s.get("declared_odometer_lever_arm_m")) {
      Vec3 v = m.odometer_lever_arm_body;
      s.vec3("declared_odometer_lever_arm_m", v);
      m.declared_odometer_lever_arm_body = v;
    }
    s.optional_number("declared_scanner_time_offset_s", m.declared_scanner_time_offset_s);
    s.optional_number("declared_odometer_time_offset_s", m.declared_odometer_time_offset_s);
    s.number("lever_arm_residual_m", m.lever_arm_residual_m);
    s.number("boresight_residual_deg", m.boresight_residual_rad, deg);
    s.number("mounting_residual_deg", m.mounting_residual_rad, deg);
    s.number("inclinometer_zero_residual_deg", m.inclinometer_zero_residual_rad, deg);
    s.number("time_offset_residual_s", m.time_offset_residual_s);
    s.finish();
  }
  if (const toml::table* t = subtable(root, doc, "truth")) {
    Section s(*t, "truth", path);
    s.number("trajectory_interval_s", c.truth.trajectory_interval_s);
    s.finish();
  }
  root.finish();
  try {
    c.validate();
  } catch (const InputError& e) {
    throw InputError(path.string(), 0, "", e.message());
  }
}

void ScenarioConfig::validate() const {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw InputError("scenario: " + what);
  };
  require(cruise_speed_m_s > 0.0 && cruise_speed_m_s <= 3.0, "cruise_speed_m_s must be in (0, 3]");
  require(scan_profiles_per_s > 0.0 && scan_profiles_per_s <= 200.0, "scan_profiles_per_s must be in (0, 200]");
  require(scan_points_per_profile >= 8 && scan_points_per_profile <= 100000,
          "scan_points_per_profile must be in [8, 100000]");
  require(survey.chainage_direction == 1 || survey.chainage_direction == -1, "chainage_direction must be 1 or -1");
  require(survey.grid_scale_factor > 0.5 && survey.grid_scale_factor < 1.5, "grid_scale_factor must be near 1");
  require(motion.static_start_s >= 0.0 && motion.static_end_s >= 0.0, "static spans must be >= 0 s");
  require(motion.travel_length_m > 0.0, "travel_length_m must be > 0");
  require(imu.rate_hz >= 1.0 && imu.rate_hz <= 2000.0, "imu rate_hz must be in [1, 2000]");
  require(odometer.rate_hz >= 1.0 && odometer.rate_hz <= 2000.0, "odometer rate_hz must be in [1, 2000]");
  require(inclinometer.rate_hz >= 1.0 && inclinometer.rate_hz <= 1000.0, "inclinometer rate_hz must be in [1, 1000]");
  require(reference.rate_hz >= 1.0 && reference.rate_hz <= 1000.0, "reference rate_hz must be in [1, 1000]");
  require(truth.trajectory_interval_s >= 1e-4 && truth.trajectory_interval_s <= 0.01,
          "truth trajectory_interval_s must be in [0.0001, 0.01]");
  require(scanner.field_of_view_rad > 0.0 && scanner.field_of_view_rad <= kTwoPi, "field_of_view_deg in (0, 360]");
  require(scanner.min_range_m >= 0.0 && scanner.max_range_m > scanner.min_range_m, "scanner ranges");
  require(inclinometer.lowpass_tau_s > 0.0, "inclinometer lowpass_tau_s must be > 0");
  require(odometer.slips_at_start >= 0 && odometer.slips_at_stop >= 0 && odometer.slips_on_wet_rail >= 0,
          "odometer slip counts must be >= 0");
  require(odometer.slip_size_min_m >= 0.0 && odometer.slip_size_max_m >= odometer.slip_size_min_m,
          "odometer slip sizes: 0 <= slip_size_min_m <= slip_size_max_m");
  require(odometer.slip_duration_s > 0.0, "odometer slip_duration_s must be > 0");
  for (const OdometerSlip& slip : odometer.slip_events) {
    require(slip.duration_s > 0.0 && slip.time_s >= 0.0, "odometer slip: time_s >= 0 and duration_s > 0");
  }
  require(odometer.scale_wander_sigma >= 0.0 && odometer.scale_wander_correlation_s > 0.0,
          "odometer scale wander: sigma >= 0, correlation > 0");
  require(imu.attitude_wander_sigma_rad >= 0.0 && imu.attitude_wander_correlation_s > 0.0,
          "imu attitude wander: sigma >= 0, correlation > 0");
  require(trolley.crab_wander_sigma_rad >= 0.0 && trolley.crab_wander_correlation_m > 0.0,
          "trolley crab wander: sigma >= 0, correlation > 0");
  require(std::abs(calibration.odometer_lever_arm_body.y()) <= 2.0, "odometer_lever_arm_m: |y| must be <= 2 m");
  std::set<std::string> ids;
  for (const TargetPlacement& t : targets) {
    require(!t.id.empty() && t.id.find_first_of(", \t\"") == std::string::npos,
            "target id \"" + t.id + "\" is empty or has a comma, quote or blank");
    require(ids.insert(t.id).second, "target id \"" + t.id + "\" is not unique");
  }
  // Travel must stay on the alignment.
  double length = 0.0;
  for (const auto& e : alignment.horizontal) length += e.length_m;
  if (!alignment.horizontal.empty()) {
    require(motion.start_distance_m >= 0.0 && motion.start_distance_m + motion.travel_length_m <= length + 1e-9,
            fmt::format("the trolley runs off the alignment ({} m + {} m > {} m)", motion.start_distance_m,
                        motion.travel_length_m, length));
  }
}

}  // namespace tmls::sim

// survey.toml (SPEC 2): reading with toml++ (every key checked for its type, unknown
// keys warned about) and writing in the SPEC layout.
#include <fmt/format.h>

#include <array>
#include <cmath>
#include <map>
#include <set>
#include <toml++/toml.h>

#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/atomic_file.hpp"
#include "tmls/io/input_file.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/io/survey_crs.hpp"

namespace tmls {
namespace {

const char* type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    default: return "nothing";
  }
}

// Reads one [section] of survey.toml; every getter marks its key as known, so that
// the keys left over can be warned about.
class Section {
 public:
  Section(const toml::table& root, std::string name, const std::string& file, bool required)
      : name_(std::move(name)), file_(file) {
    const toml::node* node = root.get(name_);
    if (!node) {
      if (required) throw InputError(file_, 0, "", fmt::format("section [{}] is missing", name_));
      return;
    }
    table_ = node->as_table();
    if (!table_) fail(*node, fmt::format("expected a table [{}], found {}", name_, type_name(*node)));
  }

  std::size_t line() const { return table_ ? table_->source().begin.line : 0; }

  const toml::node* find(const char* key) {
    known_.insert(key);
    return table_ ? table_->get(key) : nullptr;
  }

  [[noreturn]] void fail(const toml::node& node, const std::string& what) const {
    throw InputError(file_, node.source().begin.line, "", what);
  }
  [[noreturn]] void fail_key(const toml::node& node, const char* key, const std::string& what) const {
    fail(node, fmt::format("key '{}.{}': {}", name_, key, what));
  }
  [[noreturn]] void missing(const char* key) const {
    throw InputError(file_, line(), "", fmt::format("key '{}.{}' is missing", name_, key));
  }

  // Integers are accepted for floats (SPEC 2).
  static std::optional<double> as_number(const toml::node& node) {
    if (const auto* i = node.as_integer()) return static_cast<double>(i->get());
    if (const auto* f = node.as_floating_point()) return f->get();
    return std::nullopt;
  }

  void number(const char* key, double& out) {
    const toml::node* node = find(key);
    if (!node) return;
    const auto v = as_number(*node);
    if (!v) fail_key(*node, key, fmt::format("expected a number, found {}", type_name(*node)));
    if (!std::isfinite(*v)) fail_key(*node, key, "expected a finite number");
    out = *v;
  }

  // A number checked against [lo, hi] (or (lo, hi] with lo_open).
  void number_in(const char* key, double& out, double lo, double hi, bool lo_open = false) {
    number(key, out);
    const bool ok = (lo_open ? out > lo : out >= lo) && out <= hi;
    if (!ok) {
      const toml::node* node = table_->get(key);
      fail_key(*node, key, fmt::format("{} is out of range {}{}, {}]", out, lo_open ? "(" : "[", lo, hi));
    }
  }

  void integer(const char* key, long long& out) {
    const toml::node* node = find(key);
    if (!node) return;
    const auto* i = node->as_integer();
    if (!i) fail_key(*node, key, fmt::format("expected an integer, found {}", type_name(*node)));
    out = i->get();
  }

  void string(const char* key, std::string& out) {
    const toml::node* node = find(key);
    if (!node) return;
    const auto* s = node->as_string();
    if (!s) fail_key(*node, key, fmt::format("expected a string, found {}", type_name(*node)));
    out = s->get();
  }

  template <std::size_t N>
  void numbers(const char* key, std::array<double, N>& out) {
    const toml::node* node = find(key);
    if (!node) return;
    const auto* arr = node->as_array();
    const std::string expected = fmt::format("expected an array of {} numbers", N);
    if (!arr) fail_key(*node, key, fmt::format("{}, found {}", expected, type_name(*node)));
    if (arr->size() != N) fail_key(*node, key, fmt::format("{}, found {} elements", expected, arr->size()));
    for (std::size_t k = 0; k < N; ++k) {
      const auto v = as_number(*arr->get(k));
      if (!v || !std::isfinite(*v)) {
        fail_key(*arr->get(k), key, fmt::format("{}, element {} is {}", expected, k + 1, type_name(*arr->get(k))));
      }
      out[k] = *v;
    }
  }

  // numbers() with element k checked against [lo[k], hi[k]] (unit in the message).
  template <std::size_t N>
  void numbers_in(const char* key, std::array<double, N>& out, const std::array<double, N>& lo,
                  const std::array<double, N>& hi, const char* unit, const char* const* names = nullptr) {
    numbers(key, out);
    for (std::size_t k = 0; k < N; ++k) {
      if (out[k] >= lo[k] && out[k] <= hi[k]) continue;
      const toml::node* node = table_->get(key)->as_array()->get(k);
      const std::string label = names ? std::string(names[k]) : fmt::format("element {}", k + 1);
      fail_key(*node, key,
               fmt::format("{} {} {} is out of the plausible range [{}, {}] {}", label, out[k], unit, lo[k], hi[k],
                           unit));
    }
  }

  // A key that should be given: its absence is warned about (the default is used).
  void expect(const char* key, Feedback& feedback, const char* default_text) {
    if (table_ && !table_->get(key)) {
      feedback.warn(fmt::format("{}:{}: key '{}.{}' is missing; {} assumed", file_, line(), name_, key, default_text));
    }
  }

  // An array of strings (a single string is accepted too).
  void strings(const char* key, std::vector<std::string>& out) {
    const toml::node* node = find(key);
    if (!node) return;
    out.clear();
    if (const auto* s = node->as_string()) {
      out.push_back(s->get());
      return;
    }
    const auto* arr = node->as_array();
    if (!arr) fail_key(*node, key, fmt::format("expected an array of strings, found {}", type_name(*node)));
    for (std::size_t k = 0; k < arr->size(); ++k) {
      const auto* s = arr->get(k)->as_string();
      if (!s) {
        fail_key(*arr->get(k), key,
                 fmt::format("expected an array of strings, element {} is {}", k + 1, type_name(*arr->get(k))));
      }
      out.push_back(s->get());
    }
  }

  void warn_unknown(Feedback& feedback) const {
    if (!table_) return;
    for (auto&& [key, node] : *table_) {
      if (known_.contains(std::string(key.str()))) continue;
      feedback.warn(fmt::format("{}:{}: unknown key '{}.{}' (ignored)", file_, key.source().begin.line, name_,
                                key.str()));
    }
  }

  bool present() const { return table_ != nullptr; }

 private:
  std::string name_;
  std::string file_;
  const toml::table* table_ = nullptr;
  std::set<std::string> known_;
};

// Plausible ranges (docs/formats.md#survey-toml): beyond them a value is a typing or
// unit slip (mm for m, a radian for a degree), never a trolley.
constexpr double kMaxChainage_m = 1e7;          // 10,000 km
constexpr double kMaxLeverArm_m = 5.0;          // per component; a trolley is ~2 m
constexpr double kMaxOdometerLeverArm_m = 2.0;  // a wheel on a rail: |y| is half the gauge, well inside 2 m
constexpr double kMaxInclinometerZero_deg = 10.0;
constexpr double kMaxTimeOffset_s = 1e10;       // GPS seconds are ~1e9
constexpr double kMaxOdometerTimeOffset_s = 60.0;  // a latency, not a time base
constexpr std::array<double, 3> kMountingLo_deg = {-180.0, -90.0, -360.0};  // roll, pitch, heading
constexpr std::array<double, 3> kMountingHi_deg = {180.0, 90.0, 360.0};
constexpr const char* kMountingNames[] = {"roll", "pitch", "heading"};
constexpr const char* kAxisNames[] = {"x", "y", "z"};

fs::path resolve(const fs::path& folder, const std::string& name) {
  if (name.empty()) return {};
  const fs::path p(name);
  return (p.is_absolute() ? p : folder / p).lexically_normal();
}

// The form only; PROJ decides whether it knows it (io/survey_crs.hpp).
bool looks_like_crs(const std::string& crs) {
  if (crs.empty() || crs.starts_with("+") || crs.find(':') != std::string::npos) return true;  // PROJ, AUTH:CODE
  return crs.find('[') != std::string::npos && crs.back() == ']';  // WKT 1 or 2
}

}  // namespace

SurveyConfig read_survey_config(const fs::path& folder_or_toml, Feedback& feedback) {
  std::error_code ec;
  fs::path toml_path = folder_or_toml;
  if (fs::is_directory(folder_or_toml, ec)) toml_path = folder_or_toml / "survey.toml";
  if (!fs::exists(toml_path, ec) && !ec && fs::is_directory(folder_or_toml, ec)) {
    throw InputError(toml_path.string(), 0, "", "file not found (a survey folder holds survey.toml)");
  }
  check_input_file(toml_path, "survey.toml");
  toml_path = fs::absolute(toml_path, ec).lexically_normal();
  const std::string file = toml_path.string();

  toml::table root;
  try {
    root = toml::parse_file(file);
  } catch (const toml::parse_error& e) {
    throw InputError(file, e.source().begin.line, "", fmt::format("TOML syntax: {}", e.description()));
  }

  SurveyConfig config;
  config.toml_path = toml_path;
  config.folder = toml_path.parent_path();

  {  // [survey]
    Section s(root, "survey", file, false);
    s.string("name", config.survey.name);
    if (config.survey.name.empty()) config.survey.name = config.folder.filename().string();
    s.string("crs", config.survey.crs);
    if (!looks_like_crs(config.survey.crs)) {
      s.fail_key(*s.find("crs"), "crs", "expected \"\", \"EPSG:NNNN\", an OGC WKT text or a PROJ string");
    }
    s.number_in("start_chainage_m", config.survey.start_chainage_m, -kMaxChainage_m, kMaxChainage_m);
    long long direction = 1;
    s.integer("chainage_direction", direction);
    if (direction != 1 && direction != -1) {
      s.fail_key(*s.find("chainage_direction"), "chainage_direction", fmt::format("{}, expected 1 or -1", direction));
    }
    config.survey.chainage_direction = static_cast<int>(direction);
    config.survey.grid_convergence_given = s.find("grid_convergence_deg") != nullptr;
    config.survey.grid_scale_factor_given = s.find("grid_scale_factor") != nullptr;
    double convergence_deg = 0.0;
    s.number_in("grid_convergence_deg", convergence_deg, -90.0, 90.0);
    config.survey.grid_convergence_rad = deg_to_rad(convergence_deg);
    s.number_in("grid_scale_factor", config.survey.grid_scale_factor, 0.9, 1.1);
    s.warn_unknown(feedback);
  }
  {  // [files]
    Section s(root, "files", file, true);
    auto path_key = [&](const char* key, fs::path& out, bool required) {
      std::string name;
      s.string(key, name);
      if (name.empty() && required) {
        if (const toml::node* node = s.find(key)) s.fail_key(*node, key, "a file name is required");
        s.missing(key);
      }
      out = resolve(config.folder, name);
    };
    path_key("imu", config.files.imu, true);
    path_key("odometer", config.files.odometer, true);
    path_key("inclinometer", config.files.inclinometer, false);
    std::vector<std::string> scans;
    s.strings("scan", scans);
    if (scans.empty()) {
      if (const toml::node* node = s.find("scan")) s.fail_key(*node, "scan", "at least one LAS file is required");
      s.missing("scan");
    }
    for (const auto& name : scans) {
      if (name.empty()) s.fail_key(*s.find("scan"), "scan", "empty file name");
      const fs::path scan = resolve(config.folder, name);
      for (const auto& earlier : config.files.scan) {
        std::error_code same_ec;
        if (scan == earlier || fs::equivalent(scan, earlier, same_ec)) {
          s.fail_key(*s.find("scan"), "scan", fmt::format("'{}' is listed twice (its points would be placed twice)", name));
        }
      }
      config.files.scan.push_back(scan);
    }
    path_key("targets", config.files.targets, true);
    path_key("target_observations", config.files.target_observations, false);
    path_key("position_fixes", config.files.position_fixes, false);
    path_key("reference", config.files.reference, false);
    s.warn_unknown(feedback);
  }
  {  // [calibration]
    // Required: without it every lever arm and angle would silently be zero.
    Section s(root, "calibration", file, true);
    Calibration& c = config.calibration;
    for (const char* key : {"scanner_lever_arm_m", "scanner_boresight_deg", "imu_mounting_deg"}) {
      s.expect(key, feedback, "zero");
    }
    const std::array<double, 3> arm_lo = {-kMaxLeverArm_m, -kMaxLeverArm_m, -kMaxLeverArm_m};
    const std::array<double, 3> arm_hi = {kMaxLeverArm_m, kMaxLeverArm_m, kMaxLeverArm_m};
    std::array<double, 3> v3{};
    v3 = {c.scanner_lever_arm_body.x(), c.scanner_lever_arm_body.y(), c.scanner_lever_arm_body.z()};
    s.numbers_in("scanner_lever_arm_m", v3, arm_lo, arm_hi, "m", kAxisNames);
    c.scanner_lever_arm_body = Vec3(v3[0], v3[1], v3[2]);
    auto angles = [&](const char* key, MountingAngles& a) {
      std::array<double, 3> deg = {rad_to_deg(a.roll), rad_to_deg(a.pitch), rad_to_deg(a.heading)};
      s.numbers_in(key, deg, kMountingLo_deg, kMountingHi_deg, "deg", kMountingNames);  // [roll, pitch, heading], SPEC 2
      a = MountingAngles{deg_to_rad(deg[0]), deg_to_rad(deg[1]), deg_to_rad(deg[2])};
    };
    angles("scanner_boresight_deg", c.scanner_boresight);
    angles("imu_mounting_deg", c.imu_mounting);
    std::array<double, 2> zero = {rad_to_deg(c.inclinometer_zero_roll_rad), rad_to_deg(c.inclinometer_zero_pitch_rad)};
    s.numbers_in("inclinometer_zero_deg", zero, {-kMaxInclinometerZero_deg, -kMaxInclinometerZero_deg},
                 {kMaxInclinometerZero_deg, kMaxInclinometerZero_deg}, "deg", kMountingNames);
    c.inclinometer_zero_roll_rad = deg_to_rad(zero[0]);
    c.inclinometer_zero_pitch_rad = deg_to_rad(zero[1]);
    s.number_in("scanner_time_offset_s", c.scanner_time_offset_s, -kMaxTimeOffset_s, kMaxTimeOffset_s);
    v3 = {c.prism_lever_arm_body.x(), c.prism_lever_arm_body.y(), c.prism_lever_arm_body.z()};
    s.numbers_in("prism_lever_arm_m", v3, arm_lo, arm_hi, "m", kAxisNames);
    c.prism_lever_arm_body = Vec3(v3[0], v3[1], v3[2]);
    v3 = {c.odometer_lever_arm_body.x(), c.odometer_lever_arm_body.y(), c.odometer_lever_arm_body.z()};
    s.numbers_in("odometer_lever_arm_m", v3, {-kMaxOdometerLeverArm_m, -kMaxOdometerLeverArm_m, -kMaxOdometerLeverArm_m},
                 {kMaxOdometerLeverArm_m, kMaxOdometerLeverArm_m, kMaxOdometerLeverArm_m}, "m", kAxisNames);
    c.odometer_lever_arm_body = Vec3(v3[0], v3[1], v3[2]);
    s.number_in("odometer_time_offset_s", c.odometer_time_offset_s, -kMaxOdometerTimeOffset_s,
                kMaxOdometerTimeOffset_s);
    s.warn_unknown(feedback);
  }
  {  // [sensors], 1 sigma
    Section s(root, "sensors", file, false);
    SensorAccuracy& a = config.sensors;
    double v = rad_to_deg(a.gyro_bias_rad_per_s) * 3600.0;
    s.number_in("gyro_bias_deg_per_h", v, 0.0, 1000.0);
    a.gyro_bias_rad_per_s = deg_to_rad(v) / 3600.0;
    v = rad_to_deg(a.angle_random_walk_rad_per_sqrt_s) * 60.0;
    s.number_in("angle_random_walk_deg_per_sqrt_h", v, 0.0, 100.0);
    a.angle_random_walk_rad_per_sqrt_s = deg_to_rad(v) / 60.0;  // sqrt(3600 s) = 60
    v = rad_to_deg(a.heading_alignment_rad);
    s.number_in("heading_alignment_deg", v, 0.0, 180.0);
    a.heading_alignment_rad = deg_to_rad(v);
    v = rad_to_deg(a.level_alignment_rad);
    s.number_in("level_alignment_deg", v, 0.0, 90.0);
    a.level_alignment_rad = deg_to_rad(v);
    s.number_in("odometer_scale", a.odometer_scale, 0.0, 0.5);
    v = rad_to_deg(a.inclinometer_static_rad);
    s.number_in("inclinometer_static_deg", v, 0.0, 90.0);
    a.inclinometer_static_rad = deg_to_rad(v);
    v = rad_to_deg(a.inclinometer_zero_sigma_rad);
    s.number_in("inclinometer_zero_sigma_deg", v, 0.0, 10.0);
    a.inclinometer_zero_sigma_rad = deg_to_rad(v);
    s.number_in("inclinometer_time_constant_s", a.inclinometer_time_constant_s, 0.0, 10.0);
    s.number_in("control_point_m", a.control_point_m, 0.0, 10.0);
    v = a.odometer_slip_m_per_sqrt_m * std::sqrt(1000.0);
    s.number_in("odometer_slip_m_per_sqrt_km", v, 0.0, 1.0);
    a.odometer_slip_m_per_sqrt_m = v / std::sqrt(1000.0);
    s.number_in("odometer_slip_min_m", a.odometer_slip_min_m, 0.0, 1.0);
    v = rad_to_deg(a.attitude_wander_rad);
    s.number_in("attitude_wander_deg", v, 0.0, 10.0);
    a.attitude_wander_rad = deg_to_rad(v);
    s.number_in("attitude_wander_correlation_s", a.attitude_wander_correlation_s, 1e-3, 1e5);
    v = rad_to_deg(a.crab_wander_rad);
    s.number_in("crab_wander_deg", v, 0.0, 10.0);
    a.crab_wander_rad = deg_to_rad(v);
    s.number_in("crab_wander_correlation_m", a.crab_wander_correlation_m, 1e-3, 1e5);
    s.warn_unknown(feedback);
  }
  {  // [targets]
    Section s(root, "targets", file, false);
    s.number_in("diameter_m", config.targets.diameter_m, 0.0, 2.0, true);
    s.number_in("min_intensity", config.targets.min_intensity, 0.0, 65535.0);
    s.warn_unknown(feedback);
  }
  for (auto&& [key, node] : root) {
    static const std::set<std::string_view> sections = {"survey", "files", "calibration", "sensors", "targets"};
    if (!sections.contains(key.str())) {
      feedback.warn(fmt::format("{}:{}: unknown section or key '{}' (ignored)", file, key.source().begin.line, key.str()));
    }
  }
  apply_survey_crs(config, feedback);
  return config;
}

std::vector<fs::path> survey_input_files(const SurveyConfig& config) {
  const SurveyFiles& f = config.files;
  std::vector<fs::path> files = {config.toml_path, f.imu,     f.odometer,       f.inclinometer,
                                 f.targets,        f.target_observations, f.position_fixes, f.reference};
  files.insert(files.end(), f.scan.begin(), f.scan.end());
  std::erase_if(files, [](const fs::path& p) { return p.empty(); });
  return files;
}

namespace {

// A TOML basic string.
std::string toml_string(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          out += fmt::format("\\u{:04X}", static_cast<unsigned>(static_cast<unsigned char>(c)));
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

// 15 significant digits: exact for what a person typed, and hides the last-bit noise
// of the degree <-> radian round trip. Always with a '.', so TOML reads a float.
std::string num(double v) {
  if (v == 0.0) v = 0.0;  // no "-0.0"
  std::string s = fmt::format("{:.15g}", v);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

std::string deg3(const MountingAngles& a) {
  return fmt::format("[{}, {}, {}]", num(rad_to_deg(a.roll)), num(rad_to_deg(a.pitch)), num(rad_to_deg(a.heading)));
}
std::string vec3(const Vec3& v) { return fmt::format("[{}, {}, {}]", num(v.x()), num(v.y()), num(v.z())); }

std::string relative_name(const fs::path& p, const fs::path& folder) {
  if (p.empty()) return "";
  if (p.is_relative()) return p.generic_string();
  const fs::path rel = p.lexically_proximate(folder);
  return rel.generic_string();
}

}  // namespace

void write_survey_config(const SurveyConfig& config, const fs::path& toml_path) {
  std::error_code ec;
  const fs::path folder = fs::absolute(toml_path, ec).lexically_normal().parent_path();
  auto name = [&](const fs::path& p) { return toml_string(relative_name(p, folder)); };
  const SurveyInfo& s = config.survey;
  const Calibration& c = config.calibration;
  const SensorAccuracy& a = config.sensors;

  std::string scans;
  for (const auto& p : config.files.scan) scans += (scans.empty() ? "" : ", ") + name(p);

  std::string out;
  out += "[survey]\n";
  out += fmt::format("name = {}\n", toml_string(s.name));
  out += fmt::format("crs = {}\n", toml_string(s.crs));
  out += fmt::format("start_chainage_m = {}\n", num(s.start_chainage_m));
  out += fmt::format("chainage_direction = {}\n", s.chainage_direction);
  out += fmt::format("grid_convergence_deg = {}\n", num(rad_to_deg(s.grid_convergence_rad)));
  out += fmt::format("grid_scale_factor = {}\n", num(s.grid_scale_factor));
  out += "\n[files]\n";
  out += fmt::format("imu = {}\n", name(config.files.imu));
  out += fmt::format("odometer = {}\n", name(config.files.odometer));
  out += fmt::format("inclinometer = {}\n", name(config.files.inclinometer));
  out += fmt::format("scan = [{}]\n", scans);
  out += fmt::format("targets = {}\n", name(config.files.targets));
  out += fmt::format("target_observations = {}\n", name(config.files.target_observations));
  out += fmt::format("position_fixes = {}\n", name(config.files.position_fixes));
  out += fmt::format("reference = {}\n", name(config.files.reference));
  out += "\n[calibration]\n";
  out += fmt::format("scanner_lever_arm_m = {}\n", vec3(c.scanner_lever_arm_body));
  out += fmt::format("scanner_boresight_deg = {}\n", deg3(c.scanner_boresight));
  out += fmt::format("imu_mounting_deg = {}\n", deg3(c.imu_mounting));
  out += fmt::format("inclinometer_zero_deg = [{}, {}]\n", num(rad_to_deg(c.inclinometer_zero_roll_rad)),
                     num(rad_to_deg(c.inclinometer_zero_pitch_rad)));
  out += fmt::format("scanner_time_offset_s = {}\n", num(c.scanner_time_offset_s));
  out += fmt::format("prism_lever_arm_m = {}\n", vec3(c.prism_lever_arm_body));
  out += fmt::format("odometer_lever_arm_m = {}\n", vec3(c.odometer_lever_arm_body));
  out += fmt::format("odometer_time_offset_s = {}\n", num(c.odometer_time_offset_s));
  out += "\n[sensors]\n";
  out += fmt::format("gyro_bias_deg_per_h = {}\n", num(rad_to_deg(a.gyro_bias_rad_per_s) * 3600.0));
  out += fmt::format("angle_random_walk_deg_per_sqrt_h = {}\n", num(rad_to_deg(a.angle_random_walk_rad_per_sqrt_s) * 60.0));
  out += fmt::format("heading_alignment_deg = {}\n", num(rad_to_deg(a.heading_alignment_rad)));
  out += fmt::format("level_alignment_deg = {}\n", num(rad_to_deg(a.level_alignment_rad)));
  out += fmt::format("odometer_scale = {}\n", num(a.odometer_scale));
  out += fmt::format("inclinometer_static_deg = {}\n", num(rad_to_deg(a.inclinometer_static_rad)));
  out += fmt::format("inclinometer_zero_sigma_deg = {}\n", num(rad_to_deg(a.inclinometer_zero_sigma_rad)));
  out += fmt::format("inclinometer_time_constant_s = {}\n", num(a.inclinometer_time_constant_s));
  out += fmt::format("control_point_m = {}\n", num(a.control_point_m));
  out += fmt::format("odometer_slip_m_per_sqrt_km = {}\n", num(a.odometer_slip_m_per_sqrt_m * std::sqrt(1000.0)));
  out += fmt::format("odometer_slip_min_m = {}\n", num(a.odometer_slip_min_m));
  out += fmt::format("attitude_wander_deg = {}\n", num(rad_to_deg(a.attitude_wander_rad)));
  out += fmt::format("attitude_wander_correlation_s = {}\n", num(a.attitude_wander_correlation_s));
  out += fmt::format("crab_wander_deg = {}\n", num(rad_to_deg(a.crab_wander_rad)));
  out += fmt::format("crab_wander_correlation_m = {}\n", num(a.crab_wander_correlation_m));
  out += "\n[targets]\n";
  out += fmt::format("diameter_m = {}\n", num(config.targets.diameter_m));
  out += fmt::format("min_intensity = {}\n", num(config.targets.min_intensity));
  write_file_atomically(toml_path, out);
}

}  // namespace tmls

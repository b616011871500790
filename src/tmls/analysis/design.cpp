#include "tmls/analysis/design.hpp"

#include <fmt/format.h>

#include <cmath>
#include <toml++/toml.h>

#include "tmls/core/error.hpp"

namespace tmls::analysis {

Design read_design_toml(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw InputError(path.string(), 0, "", "no such file (a design: [design] radius_m, axis_height_m)");
  toml::table doc;
  try {
    doc = toml::parse_file(path.string());
  } catch (const toml::parse_error& e) {
    throw InputError(path.string(), e.source().begin.line, "", fmt::format("expected TOML: {}", e.description()));
  }
  auto fail = [&](const toml::node& n, const std::string& key, const std::string& what) {
    throw InputError(path.string(), n.source().begin.line, key, what);
  };
  for (const auto& [k, n] : doc) {
    if (k.str() != "design") fail(n, std::string(k.str()), "unknown section (expected [design])");
  }
  const toml::table* t = doc["design"].as_table();
  if (!t) throw InputError(path.string(), 1, "design", "expected a [design] section");
  Design d;
  d.file = path;
  auto number = [&](const char* key, bool required, double fallback) {
    const toml::node* n = t->get(key);
    if (!n) {
      if (required) fail(*t, std::string("design.") + key, "expected this key (a number, metres)");
      return fallback;
    }
    const auto v = n->value<double>();
    if (!v || !std::isfinite(*v)) fail(*n, std::string("design.") + key, "expected a number (metres)");
    return *v;
  };
  d.radius_m = number("radius_m", true, 0.0);
  if (!(d.radius_m > 0.0)) fail(*t->get("radius_m"), "design.radius_m", "expected a radius > 0");
  d.axis_height_m = number("axis_height_m", true, 0.0);
  std::string alignment, alignment_name;
  for (const auto& [k, n] : *t) {
    const std::string key(k.str());
    if (key == "radius_m" || key == "axis_height_m") continue;
    if (key == "alignment" || key == "alignment_name") {
      if (!n.is_string()) fail(n, "design." + key, "expected a string");
      (key == "alignment" ? alignment : alignment_name) = *n.value<std::string>();
      continue;
    }
    fail(n, "design." + key, "unknown key (expected radius_m, axis_height_m, alignment, alignment_name)");
  }
  if (!alignment.empty()) {
    std::filesystem::path p = alignment;
    if (p.is_relative()) p = path.parent_path() / p;
    d.alignment = read_landxml_alignment(p, alignment_name);
  }
  return d;
}

std::optional<DesignAxis> design_axis_at(const Design& design, const SectionFrame& frame) {
  DesignAxis axis;
  if (!design.alignment) {
    axis.centre = Vec2(0.0, design.axis_height_m);
    return axis;
  }
  const auto proj = design.alignment->project(frame.origin_nav.head<2>());
  if (!proj) return std::nullopt;
  axis.station_m = proj->station_m;
  axis.track_offset_m = proj->offset_m;
  // The design track centre lies offset_m to the right of the section origin, in the
  // plane of the section up to the small angle between the two headings.
  double up = design.axis_height_m;
  if (design.alignment->has_profile()) {
    up += design.alignment->elevation(proj->station_m) - frame.origin_nav.z();
    axis.vertical_from_profile = true;
  }
  axis.centre = Vec2(-proj->offset_m, up);
  return axis;
}

}  // namespace tmls::analysis

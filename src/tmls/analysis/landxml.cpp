#include "tmls/analysis/landxml.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <pugixml.hpp>
#include <sstream>

#include "tmls/core/error.hpp"

namespace tmls::analysis {
namespace {

constexpr double kJoinTolerance_m = 0.005;
using Kind = HorizontalElement::Kind;

class XmlFile {
 public:
  explicit XmlFile(const std::filesystem::path& path) : path_(path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path.string(), 0, "", "cannot open the file (a LandXML 1.2 alignment)");
    std::ostringstream ss;
    ss << in.rdbuf();
    text_ = ss.str();
    const pugi::xml_parse_result r = doc_.load_buffer(text_.data(), text_.size());
    if (!r) throw InputError(path.string(), line_at(static_cast<std::size_t>(r.offset)), "", fmt::format("expected well-formed XML: {}", r.description()));
  }
  std::size_t line_at(std::size_t offset) const {
    offset = std::min(offset, text_.size());
    return 1 + static_cast<std::size_t>(std::count(text_.begin(), text_.begin() + static_cast<std::ptrdiff_t>(offset), '\n'));
  }
  std::size_t line(const pugi::xml_node& n) const { return line_at(static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, n.offset_debug()))); }
  [[noreturn]] void fail(const pugi::xml_node& n, const std::string& what) const {
    throw InputError(path_.string(), line(n), n.name(), what);
  }
  const pugi::xml_document& doc() const { return doc_; }

  static bool to_number(std::string_view s, double& out) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && p == s.data() + s.size() && std::isfinite(out);
  }
  double attribute(const pugi::xml_node& n, const char* name) const {
    const pugi::xml_attribute a = n.attribute(name);
    if (!a) fail(n, fmt::format("expected the attribute {}=\"...\" (a number)", name));
    double v = 0.0;
    if (!to_number(a.value(), v)) fail(n, fmt::format("attribute {}: expected a number, found '{}'", name, a.value()));
    return v;
  }
  // A radius attribute: a number > 0, or INF (absent = INF).
  double curvature_of_radius(const pugi::xml_node& n, const char* name) const {
    const pugi::xml_attribute a = n.attribute(name);
    if (!a) return 0.0;
    std::string v = a.value();
    std::transform(v.begin(), v.end(), v.begin(), [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
    if (v == "INF" || v == "INFINITY") return 0.0;
    double r = 0.0;
    if (!to_number(a.value(), r) || !(r > 0.0)) fail(n, fmt::format("attribute {}: expected a radius > 0 or INF, found '{}'", name, a.value()));
    return 1.0 / r;
  }
  // <Child>N E [Z]</Child> -> (E, N).
  Vec2 point(const pugi::xml_node& n, const char* child) const {
    const pugi::xml_node c = n.child(child);
    if (!c) fail(n, fmt::format("expected a <{}> point (northing easting)", child));
    return point_text(c, c.child_value());
  }
  Vec2 point_text(const pugi::xml_node& c, std::string_view text) const {
    std::vector<double> v;
    std::size_t i = 0;
    while (i < text.size()) {
      while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
      std::size_t j = i;
      while (j < text.size() && !std::isspace(static_cast<unsigned char>(text[j]))) ++j;
      if (j > i) {
        double x = 0.0;
        if (!to_number(text.substr(i, j - i), x)) fail(c, fmt::format("expected numbers \"northing easting\", found '{}'", text));
        v.push_back(x);
      }
      i = j;
    }
    if (v.size() < 2 || v.size() > 3) fail(c, fmt::format("expected \"northing easting [elevation]\", found '{}'", text));
    return {v[1], v[0]};
  }

 private:
  std::filesystem::path path_;
  std::string text_;
  pugi::xml_document doc_;
};

double heading_of(const Vec2& d_en) {
  double h = std::atan2(d_en.x(), d_en.y());
  if (h < 0.0) h += 2.0 * std::numbers::pi;
  return h;
}

int rotation_sign(const XmlFile& xml, const pugi::xml_node& n) {
  const std::string rot = n.attribute("rot").value();
  if (rot == "cw") return 1;
  if (rot == "ccw") return -1;
  xml.fail(n, fmt::format("expected rot=\"cw\" or rot=\"ccw\", found '{}'", rot));
}

// Heading, then position, at u along an element (heading psi(u) = psi0 + k0 u + (k1 - k0) u^2 / (2 L)).
double heading_at(const HorizontalElement& e, double u) {
  const double dk = e.length_m > 0.0 ? (e.end_curvature - e.start_curvature) / e.length_m : 0.0;
  return e.start_heading_rad + e.start_curvature * u + 0.5 * dk * u * u;
}

Vec2 position_at(const HorizontalElement& e, double u) {
  const double psi0 = e.start_heading_rad;
  if (e.kind == Kind::Line || (e.start_curvature == 0.0 && e.end_curvature == 0.0)) {
    return e.start_en + u * Vec2(std::sin(psi0), std::cos(psi0));
  }
  if (e.kind == Kind::Curve) {
    const double k = e.start_curvature, psi = psi0 + k * u;
    return e.start_en + Vec2((std::cos(psi0) - std::cos(psi)) / k, (std::sin(psi) - std::sin(psi0)) / k);
  }
  // Clothoid: Simpson's rule on (sin psi, cos psi); 2 intervals per metre, at least 16.
  const int n = 2 * std::max(8, static_cast<int>(std::ceil(std::abs(u))));
  const double h = u / n;
  Vec2 sum = Vec2::Zero();
  for (int i = 0; i <= n; ++i) {
    const double psi = heading_at(e, i * h);
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    sum += w * Vec2(std::sin(psi), std::cos(psi));
  }
  return e.start_en + sum * (h / 3.0);
}

}  // namespace

double DesignAlignment::length_m() const {
  return elements.empty() ? 0.0 : elements.back().start_distance_m + elements.back().length_m;
}

AlignmentPoint DesignAlignment::at(double d) const {
  d = std::clamp(d, 0.0, length_m());
  auto it = std::upper_bound(elements.begin(), elements.end(), d,
                             [](double x, const HorizontalElement& e) { return x < e.start_distance_m; });
  const HorizontalElement& e = it == elements.begin() ? elements.front() : *(it - 1);
  const double u = d - e.start_distance_m;
  return {position_at(e, u), heading_at(e, u)};
}

void DesignAlignment::prepare() {
  samples_.clear();
  const double L = length_m();
  const int n = std::max(1, static_cast<int>(std::ceil(L / sample_step_)));
  for (int i = 0; i <= n; ++i) samples_.push_back(at(std::min(L, i * sample_step_)).en);
}

std::optional<Projection> DesignAlignment::project(const Vec2& en) const {
  if (samples_.empty()) return std::nullopt;
  std::size_t best = 0;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < samples_.size(); ++i) {
    const double d2 = (samples_[i] - en).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = i;
    }
  }
  double d = std::min(length_m(), static_cast<double>(best) * sample_step_);
  const double L = length_m();
  for (int it = 0; it < 20; ++it) {
    const AlignmentPoint a = at(d);
    const double step = (en - a.en).dot(Vec2(std::sin(a.heading_rad), std::cos(a.heading_rad)));
    d += step;
    if (d < -1e-6 || d > L + 1e-6) return std::nullopt;
    d = std::clamp(d, 0.0, L);
    if (std::abs(step) < 1e-9) break;
  }
  const AlignmentPoint a = at(d);
  Projection p;
  p.distance_m = d;
  p.station_m = start_station_m + d;
  p.offset_m = (en - a.en).dot(Vec2(-std::cos(a.heading_rad), std::sin(a.heading_rad)));
  return p;
}

double DesignAlignment::elevation(double s) const {
  const auto& v = profile;
  if (v.size() == 1) return v.front().elevation_m;
  std::size_t i = 0;
  while (i + 2 < v.size() && s >= v[i + 1].station_m) ++i;
  const auto grade = [&](std::size_t k) { return (v[k + 1].elevation_m - v[k].elevation_m) / (v[k + 1].station_m - v[k].station_m); };
  double z = v[i].elevation_m + grade(i) * (s - v[i].station_m);
  for (std::size_t j = 1; j + 1 < v.size(); ++j) {
    const double Lc = v[j].curve_length_m;
    if (Lc <= 0.0 || std::abs(s - v[j].station_m) >= 0.5 * Lc) continue;
    const double g_in = grade(j - 1), g_out = grade(j);
    const double bvc = v[j].station_m - 0.5 * Lc;
    const double x = s - bvc;
    z = v[j].elevation_m - g_in * 0.5 * Lc + g_in * x + (g_out - g_in) / (2.0 * Lc) * x * x;
  }
  return z;
}

DesignAlignment read_landxml_alignment(const std::filesystem::path& path, const std::string& name) {
  const XmlFile xml(path);
  const pugi::xml_node root = xml.doc().child("LandXML");
  if (!root) throw InputError(path.string(), 1, "", "expected a <LandXML> root element (LandXML 1.2)");
  const pugi::xml_node alignments = root.child("Alignments");
  if (!alignments) xml.fail(root, "expected an <Alignments> element");
  pugi::xml_node al;
  for (pugi::xml_node a : alignments.children("Alignment")) {
    if (name.empty() || name == a.attribute("name").value()) {
      al = a;
      break;
    }
  }
  if (!al) xml.fail(alignments, name.empty() ? "expected an <Alignment>" : fmt::format("expected an <Alignment name=\"{}\">", name));

  DesignAlignment out;
  out.name = al.attribute("name").value();
  out.start_station_m = al.attribute("staStart") ? xml.attribute(al, "staStart") : 0.0;
  const pugi::xml_node geom = al.child("CoordGeom");
  if (!geom) xml.fail(al, "expected a <CoordGeom> with the horizontal geometry");
  double distance = 0.0;
  for (pugi::xml_node n : geom.children()) {
    if (n.type() != pugi::node_element) continue;
    HorizontalElement e;
    e.line = xml.line(n);
    e.start_distance_m = distance;
    const std::string kind = n.name();
    Vec2 end_en;
    if (kind == "Line") {
      e.kind = Kind::Line;
      e.start_en = xml.point(n, "Start");
      end_en = xml.point(n, "End");
      e.length_m = (end_en - e.start_en).norm();
      if (!(e.length_m > 0.0)) xml.fail(n, "expected a line of some length: Start and End are the same point");
      e.start_heading_rad = heading_of(end_en - e.start_en);
      if (n.attribute("length") && std::abs(xml.attribute(n, "length") - e.length_m) > kJoinTolerance_m) {
        xml.fail(n, fmt::format("expected length=\"{:.4f}\" (from Start to End), found {}", e.length_m, n.attribute("length").value()));
      }
    } else if (kind == "Curve") {
      e.kind = Kind::Curve;
      const int sign = rotation_sign(xml, n);
      e.start_en = xml.point(n, "Start");
      const Vec2 centre = xml.point(n, "Center");
      end_en = xml.point(n, "End");
      const Vec2 r0 = e.start_en - centre, r1 = end_en - centre;
      const double radius = n.attribute("radius") ? xml.attribute(n, "radius") : r0.norm();
      if (!(radius > 0.0)) xml.fail(n, "expected radius > 0");
      if (std::abs(r0.norm() - radius) > kJoinTolerance_m || std::abs(r1.norm() - radius) > kJoinTolerance_m) {
        xml.fail(n, fmt::format("expected Start and End at radius {} from Center, found {:.4f} and {:.4f}", radius, r0.norm(), r1.norm()));
      }
      e.start_curvature = e.end_curvature = sign / radius;
      // Clockwise (cw) round the centre in (E, N): tangent = r rotated by -90 deg.
      const Vec2 t = sign > 0 ? Vec2(r0.y(), -r0.x()) : Vec2(-r0.y(), r0.x());
      e.start_heading_rad = heading_of(t);
      if (n.attribute("length")) {
        e.length_m = xml.attribute(n, "length");
      } else {
        // Swept angle in the sense of the rotation, (0, 2 pi).
        double a = std::atan2(r0.x() * r1.y() - r0.y() * r1.x(), r0.dot(r1));  // ccw angle in (E, N)
        if (sign > 0) a = -a;
        if (a <= 0.0) a += 2.0 * std::numbers::pi;
        e.length_m = a * radius;
      }
      if (!(e.length_m > 0.0)) xml.fail(n, "expected length > 0");
    } else if (kind == "Spiral") {
      e.kind = Kind::Spiral;
      const std::string type = n.attribute("spiType").value();
      if (!type.empty() && type != "clothoid") xml.fail(n, fmt::format("expected spiType=\"clothoid\", found '{}'", type));
      const int sign = rotation_sign(xml, n);
      e.length_m = xml.attribute(n, "length");
      if (!(e.length_m > 0.0)) xml.fail(n, "expected length > 0");
      e.start_curvature = sign * xml.curvature_of_radius(n, "radiusStart");
      e.end_curvature = sign * xml.curvature_of_radius(n, "radiusEnd");
      e.start_en = xml.point(n, "Start");
      const Vec2 pi = xml.point(n, "PI");
      end_en = xml.point(n, "End");
      e.start_heading_rad = heading_of(pi - e.start_en);
    } else {
      xml.fail(n, fmt::format("expected <Line>, <Curve> or <Spiral> (clothoid), found <{}>", kind));
    }
    if (!out.elements.empty()) {
      const HorizontalElement& prev = out.elements.back();
      const Vec2 prev_end = position_at(prev, prev.length_m);
      const double gap = (prev_end - e.start_en).norm();
      if (gap > kJoinTolerance_m) {
        xml.fail(n, fmt::format("expected the element to start where the one before ends (line {}); they are {:.4f} m apart", prev.line, gap));
      }
    }
    const double miss = (position_at(e, e.length_m) - end_en).norm();
    if (miss > kJoinTolerance_m) {
      xml.fail(n, fmt::format("expected <End> where the geometry ends: {:.4f} m from the end computed from Start, length and radii", miss));
    }
    out.elements.push_back(e);
    distance += e.length_m;
  }
  if (out.elements.empty()) xml.fail(geom, "expected at least one <Line>, <Curve> or <Spiral>");

  if (const pugi::xml_node prof = al.child("Profile").child("ProfAlign")) {
    for (pugi::xml_node n : prof.children()) {
      if (n.type() != pugi::node_element) continue;
      const std::string kind = n.name();
      ProfileVertex v;
      if (kind == "PVI" || kind == "ParaCurve") {
        const Vec2 se = xml.point_text(n, n.child_value());  // "station elevation" -> (elevation, station)
        v.station_m = se.y();
        v.elevation_m = se.x();
        if (kind == "ParaCurve") {
          v.curve_length_m = xml.attribute(n, "length");
          if (!(v.curve_length_m > 0.0)) xml.fail(n, "expected length > 0");
        }
      } else {
        xml.fail(n, fmt::format("expected <PVI> or <ParaCurve>, found <{}>", kind));
      }
      if (!out.profile.empty() && !(v.station_m > out.profile.back().station_m)) {
        xml.fail(n, fmt::format("expected a station after {}", out.profile.back().station_m));
      }
      out.profile.push_back(v);
    }
    if (out.profile.empty()) xml.fail(prof, "expected <PVI> vertices");
    if (out.profile.front().curve_length_m > 0.0 || out.profile.back().curve_length_m > 0.0) {
      xml.fail(prof, "expected the first and last vertex to be a <PVI>");
    }
    for (std::size_t j = 1; j + 1 < out.profile.size(); ++j) {
      const auto& v = out.profile[j];
      if (v.station_m - 0.5 * v.curve_length_m < out.profile[j - 1].station_m ||
          v.station_m + 0.5 * v.curve_length_m > out.profile[j + 1].station_m) {
        xml.fail(prof, fmt::format("expected the ParaCurve at station {} to lie between its neighbouring vertices", v.station_m));
      }
    }
  }
  out.prepare();
  return out;
}

}  // namespace tmls::analysis

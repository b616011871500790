#include "tmls/analysis/envelope.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "tmls/core/error.hpp"
#include "tmls/io/csv.hpp"

namespace tmls::analysis {
namespace {

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

bool segments_cross(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a);
  const double d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)) && d1 != 0 && d2 != 0 && d3 != 0 && d4 != 0;
}

}  // namespace

double Envelope::min_above_rail_m() const {
  double m = std::numeric_limits<double>::infinity();
  for (const Vec2& v : vertices) m = std::min(m, v.y());
  return m;
}

bool Envelope::contains(const Vec2& p) const {
  bool inside = false;
  const std::size_t n = vertices.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2& a = vertices[i];
    const Vec2& b = vertices[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x) inside = !inside;
    }
  }
  return inside;
}

double Envelope::boundary_distance(const Vec2& p, Vec2* nearest) const {
  double best = std::numeric_limits<double>::infinity();
  const std::size_t n = vertices.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = vertices[i];
    const Vec2& b = vertices[(i + 1) % n];
    const Vec2 ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    const Vec2 q = a + t * ab;
    const double d = (p - q).norm();
    if (d < best) {
      best = d;
      if (nearest) *nearest = q;
    }
  }
  return best;
}

Envelope read_envelope_csv(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw InputError(path.string(), 0, "", "no such file (a kinematic envelope: across_m, above_rail_m)");
  CsvReader csv(path, {"across_m", "above_rail_m"});
  Envelope e;
  std::vector<std::size_t> lines;
  while (csv.next()) {
    const Vec2 v(csv.number(0), csv.number(1));
    if (!e.vertices.empty() && (v - e.vertices.back()).norm() < 1e-9) {
      csv.fail_row(fmt::format("expected a vertex different from the one before (line {})", lines.back()));
    }
    e.vertices.push_back(v);
    lines.push_back(csv.line());
  }
  if (e.vertices.size() < 3) {
    throw InputError(path.string(), lines.empty() ? 0 : lines.back(), "",
                     fmt::format("expected at least 3 vertices of a polygon, found {}", e.vertices.size()));
  }
  if ((e.vertices.front() - e.vertices.back()).norm() < 1e-9) {  // closed by repeating the first vertex: fine
    e.vertices.pop_back();
    lines.pop_back();
  }
  const std::size_t n = e.vertices.size();
  double area2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    area2 += cross(e.vertices[i], e.vertices[(i + 1) % n]);
    for (std::size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // neighbours through the closing edge
      if (segments_cross(e.vertices[i], e.vertices[(i + 1) % n], e.vertices[j], e.vertices[(j + 1) % n])) {
        throw InputError(path.string(), lines[j], "",
                         fmt::format("expected a simple polygon: the edge from this vertex crosses the edge from line {}", lines[i]));
      }
    }
  }
  if (std::abs(area2) < 1e-6) throw InputError(path.string(), lines.front(), "", "expected a polygon with an area, the vertices are on a line");
  return e;
}

}  // namespace tmls::analysis

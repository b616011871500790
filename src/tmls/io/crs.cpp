#include "tmls/io/crs.hpp"

#include <fmt/format.h>
#include <proj.h>

#include <cctype>
#include <cmath>
#include <stdexcept>

#include "tmls/core/error.hpp"

namespace tmls {

struct Crs::Impl {
  PJ_CONTEXT* ctx = nullptr;
  PJ* crs = nullptr;        // as given
  PJ* horizontal = nullptr; // its projected part
  PJ* to_geo = nullptr;     // grid (E, N) -> (lon, lat) degrees
  std::string name, geographic_name, wkt1;
  double a = 0.0, e2 = 0.0; // ellipsoid

  ~Impl() {
    if (to_geo) proj_destroy(to_geo);
    if (horizontal && horizontal != crs) proj_destroy(horizontal);
    if (crs) proj_destroy(crs);
    if (ctx) proj_context_destroy(ctx);
  }
};

namespace {

bool is_auth_code(const std::string& s) {
  const auto colon = s.find(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == s.size()) return false;
  for (std::size_t k = 0; k < colon; ++k) {
    if (!std::isalnum(static_cast<unsigned char>(s[k])) && s[k] != '_') return false;
  }
  for (std::size_t k = colon + 1; k < s.size(); ++k) {
    if (!std::isalnum(static_cast<unsigned char>(s[k])) && s[k] != '+' && s[k] != ':') return false;
  }
  return true;
}

}  // namespace

Crs::Crs(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Crs::Crs(Crs&&) noexcept = default;
Crs& Crs::operator=(Crs&&) noexcept = default;
Crs::~Crs() = default;

Crs Crs::resolve(const std::string& definition, const std::string& file) {
  auto fail = [&](const std::string& why) -> Crs { throw InputError(file, 0, "crs", why); };
  auto m = std::make_unique<Impl>();
  m->ctx = proj_context_create();
  if (!m->ctx) throw std::runtime_error("PROJ: cannot create a context");
  proj_log_level(m->ctx, PJ_LOG_NONE);
  const std::string shown = definition.size() > 60 ? definition.substr(0, 60) + "..." : definition;
  // Only the three documented forms: PROJ's own proj_create() would also take a
  // bare name and match it loosely ("foo" finds a CRS).
  if (definition.find('[') != std::string::npos) {
    PROJ_STRING_LIST warnings = nullptr, errors = nullptr;
    const char* options[] = {"STRICT=NO", nullptr};
    m->crs = proj_create_from_wkt(m->ctx, definition.c_str(), options, &warnings, &errors);
    std::string why;
    for (PROJ_STRING_LIST e = errors; e && *e; ++e) why += std::string(why.empty() ? "" : "; ") + *e;
    proj_string_list_destroy(warnings);
    proj_string_list_destroy(errors);
    if (!m->crs) return fail(fmt::format("PROJ cannot read the WKT \"{}\"{}", shown, why.empty() ? "" : ": " + why));
  } else if (definition.starts_with("+")) {
    const std::string text = definition.find("+type=crs") == std::string::npos ? definition + " +type=crs" : definition;
    m->crs = proj_create(m->ctx, text.c_str());
  } else if (is_auth_code(definition)) {
    m->crs = proj_create(m->ctx, definition.c_str());
  } else {
    return fail(fmt::format("\"{}\" is not a CRS: expected AUTHORITY:CODE (EPSG:32650), an OGC WKT or a PROJ "
                            "string (+proj=...)",
                            shown));
  }
  if (!m->crs || !proj_is_crs(m->crs)) {
    return fail(fmt::format("PROJ does not know the CRS \"{}\"{}", shown,
                            m->crs ? "" : fmt::format(" ({})", proj_context_errno_string(m->ctx, proj_context_errno(m->ctx)))));
  }
  m->horizontal = m->crs;
  if (proj_get_type(m->crs) == PJ_TYPE_COMPOUND_CRS) m->horizontal = proj_crs_get_sub_crs(m->ctx, m->crs, 0);
  if (!m->horizontal || proj_get_type(m->horizontal) != PJ_TYPE_PROJECTED_CRS) {
    return fail(fmt::format("\"{}\" ({}) is not a projected CRS: the survey's East/North are grid metres",
                            shown, proj_get_name(m->crs) ? proj_get_name(m->crs) : "?"));
  }
  m->name = proj_get_name(m->crs) ? proj_get_name(m->crs) : "";
  const char* wkt_options[] = {"MULTILINE=NO", nullptr};
  const char* wkt = proj_as_wkt(m->ctx, m->crs, PJ_WKT1_GDAL, wkt_options);
  if (!wkt) return fail(fmt::format("PROJ cannot write \"{}\" as OGC WKT 1", shown));
  m->wkt1 = wkt;

  PJ* geodetic = proj_crs_get_geodetic_crs(m->ctx, m->horizontal);
  if (!geodetic) return fail(fmt::format("\"{}\" has no geodetic CRS", shown));
  m->geographic_name = proj_get_name(geodetic) ? proj_get_name(geodetic) : "";
  PJ* ellipsoid = proj_get_ellipsoid(m->ctx, geodetic);
  double b = 0.0, inv_f = 0.0;
  int computed = 0;
  if (!ellipsoid || !proj_ellipsoid_get_parameters(m->ctx, ellipsoid, &m->a, &b, &computed, &inv_f)) {
    if (ellipsoid) proj_destroy(ellipsoid);
    proj_destroy(geodetic);
    return fail(fmt::format("\"{}\": no ellipsoid", shown));
  }
  m->e2 = 1.0 - (b * b) / (m->a * m->a);
  proj_destroy(ellipsoid);
  PJ* op = proj_create_crs_to_crs_from_pj(m->ctx, m->horizontal, geodetic, nullptr, nullptr);
  proj_destroy(geodetic);
  if (!op) return fail(fmt::format("\"{}\": PROJ has no inverse projection", shown));
  // Traditional GIS order on both sides: (East, North) -> (longitude, latitude) degrees.
  m->to_geo = proj_normalize_for_visualization(m->ctx, op);
  proj_destroy(op);
  if (!m->to_geo) return fail(fmt::format("\"{}\": PROJ has no inverse projection", shown));
  return Crs(std::move(m));
}

const std::string& Crs::name() const { return impl_->name; }
const std::string& Crs::geographic_name() const { return impl_->geographic_name; }
const std::string& Crs::wkt1() const { return impl_->wkt1; }

GeographicPoint Crs::to_geographic(double east_m, double north_m) const {
  const PJ_COORD out = proj_trans(impl_->to_geo, PJ_FWD, proj_coord(east_m, north_m, 0.0, 0.0));
  GeographicPoint g;
  g.longitude_rad = out.lp.lam * (M_PI / 180.0);
  g.latitude_rad = out.lp.phi * (M_PI / 180.0);
  return g;
}

void Crs::to_grid(const GeographicPoint& g, double& east_m, double& north_m) const {
  const PJ_COORD out = proj_trans(impl_->to_geo, PJ_INV,
                                  proj_coord(g.longitude_rad * (180.0 / M_PI), g.latitude_rad * (180.0 / M_PI), 0.0, 0.0));
  east_m = out.xy.x;
  north_m = out.xy.y;
}

GridFactors Crs::factors_at(double east_m, double north_m) const {
  const GeographicPoint c = to_geographic(east_m, north_m);
  constexpr double d = 1e-6;  // rad
  double e1, n1, e2, n2;
  // Along the meridian: the grid direction of true North.
  to_grid({c.latitude_rad + d, c.longitude_rad}, e2, n2);
  to_grid({c.latitude_rad - d, c.longitude_rad}, e1, n1);
  GridFactors f;
  // True North points at grid azimuth atan2(dE, dN) = -gamma (grid = true - gamma).
  f.convergence_rad = -std::atan2(e2 - e1, n2 - n1);
  // Along the parallel: grid length against N cos(lat) d_lon on the ellipsoid.
  to_grid({c.latitude_rad, c.longitude_rad + d}, e2, n2);
  to_grid({c.latitude_rad, c.longitude_rad - d}, e1, n1);
  const double s = std::sin(c.latitude_rad);
  const double prime_vertical = impl_->a / std::sqrt(1.0 - impl_->e2 * s * s);
  f.scale_factor = std::hypot(e2 - e1, n2 - n1) / (prime_vertical * std::cos(c.latitude_rad) * 2.0 * d);
  return f;
}

}  // namespace tmls

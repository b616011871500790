#pragma once
// The survey's coordinate reference system through PROJ (docs/formats.md#crs).
// The engineering frame's East/North are the coordinates of a projected CRS when
// survey.toml names one (SPEC 1: a conformal grid); this resolves the name, gives
// the OGC WKT the LAS files carry, the grid convergence and point scale factor at a
// place, and geographic coordinates for the SBET trajectory.
#include <memory>
#include <string>

namespace tmls {

struct GridFactors {
  // Meridian convergence gamma: grid heading = true heading - gamma (SPEC 1), i.e. the
  // azimuth of grid North measured from true North, clockwise positive.
  double convergence_rad = 0.0;
  double scale_factor = 1.0;  // point scale k of the (conformal) projection
};

struct GeographicPoint {
  double latitude_rad = 0.0;
  double longitude_rad = 0.0;
};

class Crs {
 public:
  // `definition`: "AUTH:CODE" (EPSG:32650, a compound EPSG:32650+5773), an OGC WKT
  // (1 or 2) or a PROJ string (+proj=utm +zone=50 ...). Throws InputError naming
  // `file` and the key `crs` when PROJ does not know it or it is not a projected CRS
  // (or a compound one with a projected horizontal part).
  static Crs resolve(const std::string& definition, const std::string& file);

  Crs(Crs&&) noexcept;
  Crs& operator=(Crs&&) noexcept;
  ~Crs();

  const std::string& name() const;             // e.g. "WGS 84 / UTM zone 50N"
  const std::string& geographic_name() const;  // its geodetic CRS, e.g. "WGS 84"
  // OGC WKT 1 (the Coordinate Transformation Service dialect, 01-009, that the LAS
  // 1.4 R15 2112 record asks for), on one line.
  const std::string& wkt1() const;

  // Geographic coordinates (on the CRS's own geodetic datum) of grid East/North.
  GeographicPoint to_geographic(double east_m, double north_m) const;
  // Grid East/North of geographic coordinates.
  void to_grid(const GeographicPoint& g, double& east_m, double& north_m) const;
  // Convergence and scale at grid East/North, by central differences of the
  // projection over +-1e-6 rad (about 6 m): grid North's direction along the
  // meridian, and the grid length of a parallel arc against its length on the
  // ellipsoid (N cos(lat) d_lon).
  GridFactors factors_at(double east_m, double north_m) const;

 private:
  struct Impl;
  explicit Crs(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace tmls

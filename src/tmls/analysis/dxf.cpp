#include "tmls/analysis/dxf.hpp"

#include <dxflib/dl_dxf.h>
#include <dxflib/dl_writer_ascii.h>

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>

#include "tmls/analysis/sections.hpp"
#include "tmls/core/chainage.hpp"
#include "tmls/core/error.hpp"

namespace tmls::analysis {
namespace {

// dxflib's ASCII writer flushes the file after every real number (one write(2) per
// coordinate); this one formats reals with fmt (micrometres, trailing zeros cut, as
// dxflib does) and leaves the buffering to the stream.
class BufferedWriter : public DL_WriterA {
 public:
  using DL_WriterA::DL_WriterA;
  void dxfReal(int gc, double value) const override {
    char buf[64];
    auto end = fmt::format_to_n(buf, sizeof buf - 1, "{:.6f}", value).out;
    *end = '\0';
    char* dot = std::strchr(buf, '.');
    if (dot) {
      char* last = end - 1;
      while (last > dot + 1 && *last == '0') *last-- = '\0';
    }
    dxfString(gc, buf);
  }
};

constexpr int kRed = 1, kYellow = 2, kGreen = 3, kCyan = 4, kWhite = 7;

void polyline(DL_Dxf& dxf, DL_WriterA& dw, const std::vector<Vec2>& v, bool closed, const std::string& layer, int color) {
  if (v.size() < 2) return;
  dxf.writePolyline(dw, DL_PolylineData(static_cast<int>(v.size()), 0, 0, closed ? 1 : 0), DL_Attributes(layer, color, -1, "BYLAYER", 1.0));
  for (const Vec2& p : v) dxf.writeVertex(dw, DL_VertexData(p.x(), p.y(), 0.0, 0.0));
  dxf.writePolylineEnd(dw);
}

std::vector<Vec2> ring(const std::function<Vec2(double)>& at, int n = 180) {
  std::vector<Vec2> v;
  for (int i = 0; i < n; ++i) v.push_back(at(2.0 * std::numbers::pi * i / n));
  return v;
}

// The lining points in order round the centre, one per bin (the point of median distance).
std::vector<Vec2> lining_outline(const SectionResult& s) {
  constexpr int bins = 720;
  std::vector<std::vector<std::pair<double, Vec2>>> bin(bins);
  const Vec2 c = s.fit.circle.centre;
  for (std::size_t i = 0; i < s.cut.points.size(); ++i) {
    if (!s.fit.lining[i]) continue;
    const Vec2 d = s.cut.points[i] - c;
    double a = std::atan2(d.y(), d.x());
    if (a < 0) a += 2.0 * std::numbers::pi;
    const int b = std::min(bins - 1, static_cast<int>(a / (2.0 * std::numbers::pi) * bins));
    bin[static_cast<std::size_t>(b)].push_back({d.norm(), s.cut.points[i]});
  }
  std::vector<Vec2> out;
  for (auto& b : bin) {
    if (b.empty()) continue;
    auto mid = b.begin() + static_cast<std::ptrdiff_t>(b.size() / 2);
    std::nth_element(b.begin(), mid, b.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    out.push_back(mid->second);
  }
  return out;
}

}  // namespace

void write_sections_dxf(const std::filesystem::path& path, const SectionsRun& run) {
  DL_Dxf dxf;
  auto dw = std::make_unique<BufferedWriter>(path.string().c_str(), DL_Codes::AC1015);
  if (dw->openFailed()) throw std::runtime_error("cannot write " + path.string());
  dxf.writeHeader(*dw);
  dw->sectionEnd();
  dw->sectionTables();
  dxf.writeVPort(*dw);
  dw->tableLinetypes(3);
  dxf.writeLinetype(*dw, DL_LinetypeData("BYBLOCK", "BYBLOCK", 0, 0, 0.0));
  dxf.writeLinetype(*dw, DL_LinetypeData("BYLAYER", "BYLAYER", 0, 0, 0.0));
  dxf.writeLinetype(*dw, DL_LinetypeData("CONTINUOUS", "Continuous", 0, 0, 0.0));
  dw->tableEnd();
  dw->tableLayers(static_cast<int>(run.sections.size()) + 1);
  dxf.writeLayer(*dw, DL_LayerData("0", 0), DL_Attributes("", kWhite, 100, "CONTINUOUS", 1.0));
  for (const SectionResult& s : run.sections) {
    dxf.writeLayer(*dw, DL_LayerData(format_chainage(s.frame.chainage_m), 0), DL_Attributes("", kWhite, 100, "CONTINUOUS", 1.0));
  }
  dw->tableEnd();
  dw->tableStyle(1);
  dxf.writeStyle(*dw, DL_StyleData("standard", 0, 2.5, 1.0, 0.0, 0, 2.5, "txt", ""));
  dw->tableEnd();
  dxf.writeView(*dw);
  dxf.writeUcs(*dw);
  dw->tableAppid(1);
  dxf.writeAppid(*dw, "ACAD");
  dw->tableEnd();
  dxf.writeDimStyle(*dw, 1, 1, 1, 1, 1);
  dxf.writeBlockRecord(*dw);
  dw->tableEnd();
  dw->sectionEnd();
  dw->sectionBlocks();
  dxf.writeBlock(*dw, DL_BlockData("*Model_Space", 0, 0.0, 0.0, 0.0));
  dxf.writeEndBlock(*dw, "*Model_Space");
  dxf.writeBlock(*dw, DL_BlockData("*Paper_Space", 0, 0.0, 0.0, 0.0));
  dxf.writeEndBlock(*dw, "*Paper_Space");
  dxf.writeBlock(*dw, DL_BlockData("*Paper_Space0", 0, 0.0, 0.0, 0.0));
  dxf.writeEndBlock(*dw, "*Paper_Space0");
  dw->sectionEnd();

  dw->sectionEntities();
  for (const SectionResult& s : run.sections) {
    const std::string layer = format_chainage(s.frame.chainage_m);
    if (s.fit.status == SectionStatus::Ok) {
      polyline(dxf, *dw, lining_outline(s), false, layer, kWhite);
      const Circle& c = s.fit.circle;
      polyline(dxf, *dw, ring([&](double a) { return Vec2(c.centre + c.radius_m * Vec2(std::cos(a), std::sin(a))); }), true, layer, kGreen);
      const Ellipse& e = s.fit.ellipse;
      const Vec2 major(std::cos(e.major_axis_rad), std::sin(e.major_axis_rad)), minor(-major.y(), major.x());
      polyline(dxf, *dw, ring([&](double a) { return Vec2(e.centre + e.semi_major_m * std::cos(a) * major + e.semi_minor_m * std::sin(a) * minor); }), true, layer, kCyan);
    }
    if (run.design && s.design_axis) {
      const Vec2 dc = s.design_axis->centre;
      const double R = run.design->radius_m;
      polyline(dxf, *dw, ring([&](double a) { return Vec2(dc + R * Vec2(std::cos(a), std::sin(a))); }), true, layer, kYellow);
    }
    if (run.envelope) {
      std::vector<Vec2> v;
      for (const Vec2& t : run.envelope->vertices) v.push_back(s.frame.track_to_section(t));
      polyline(dxf, *dw, v, true, layer, kRed);
    }
  }
  dw->sectionEnd();
  dxf.writeObjects(*dw);
  dxf.writeObjectsEnd(*dw);
  dw->dxfEOF();
  dw->close();
}

}  // namespace tmls::analysis

#pragma once
// OUT/sections/sections.dxf for CAD users, written with dxflib (docs/formats.md#sections):
// a layer per section named by its chainage (K0+010.000), the section's lining points
// as a polyline in order round the fitted centre (one point per 0.5 deg: the
// median-distance point of each bin), the fitted circle and ellipse as closed
// polylines (180 vertices), and with a design the design circle, with an envelope the
// envelope rolled with the cant. Drawing units metres; x = across, y = up.
#include <filesystem>

namespace tmls::analysis {

struct SectionsRun;

// Writes `path` (the caller stages it; dxflib writes the file by name).
void write_sections_dxf(const std::filesystem::path& path, const SectionsRun& run);

}  // namespace tmls::analysis

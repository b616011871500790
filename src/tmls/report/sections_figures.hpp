#pragma once
// The report's tunnel-section pages, from the files of OUT/sections and of a compare
// folder only (docs/report.md#tunnel-sections, files in docs/formats.md#sections):
// convergence along chainage, the design deviation map, the clearance along chainage
// with the worst sections drawn, and the compare page.
#include <filesystem>
#include <string>

#include "tmls/report/figures.hpp"
#include "tmls/report/gnuplot.hpp"

namespace tmls::report {

// One figure as HTML (the SVG inlined, or a "No plot" note); counts drawn / missing.
struct FigureCounter {
  int drawn = 0, missing = 0, next_id = 0;
  std::string prefix = "s";
};
std::string figure_html(const Gnuplot& gp, const FigureScript& fig, const std::string& caption, FigureCounter& counter,
                        const std::string& css = "fig");

// The body of the report's section on OUT/sections ("" when there is none).
std::string sections_report_html(const std::filesystem::path& out_dir, const Gnuplot& gp, FigureCounter& counter);

// dir/compare.html from dir/compare.csv and dir/compare_map.csv, in the report's style.
void write_compare_html(const std::filesystem::path& dir, const std::string& gnuplot = "gnuplot");

}  // namespace tmls::report

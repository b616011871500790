#pragma once
// The report's plots as gnuplot scripts (body after the terminal line; see
// gnuplot.hpp). Each takes the data already read and returns the script, or the
// reason there is no plot. Figure numbers refer to Han et al. 2022.
#include <string>
#include <utility>
#include <vector>

#include "tmls/report/cloud_views.hpp"
#include "tmls/report/output_folder.hpp"

namespace tmls::report {

struct FigureScript {
  std::string body;          // empty: no plot
  int width = 960, height = 420;
  std::string missing;       // why there is no plot
  std::vector<std::pair<std::string, std::string>> files;  // binary data files (Gnuplot::svg)
  // PNG files (png_image.hpp) that take the place, in order, of the pictures of the
  // images gnuplot draws (substitute_svg_images): gnuplot draws a stand-in and the
  // axes, the pixels are encoded here.
  std::vector<std::string> images;
};

// Chainage tick marks in K0+050 notation over [c0, c1], about `ticks` of them.
std::string chainage_xtics(double c0, double c1, int ticks = 8, const std::string& axis = "x");

// Every k-th index so that at most `max_points` remain (the last one kept).
std::vector<std::size_t> thin(std::size_t n, std::size_t max_points);

// The smallest and largest finite values of v (+inf, -inf when there is none).
std::pair<double, double> finite_range(const std::vector<double>& v);

// Lateral/vertical component of an (east, north) difference on the left axis of heading.
double lateral_left_m(double d_east_m, double d_north_m, double heading_deg);

FigureScript plan_view_figure(const OutputFolder& folder);
// Fig. 21: against the reference (deviations.csv) or, without one, the correction
// applied (dead reckoning - corrected) and the residuals at the targets.
FigureScript deviation_figure(const OutputFolder& folder, bool* against_reference);
FigureScript roll_figure(const OutputFolder& folder);                 // Fig. 15
FigureScript smoothing_figure(const OutputFolder& folder, double window_s = 4.0);  // Fig. 16
FigureScript error_states_figure(const OutputFolder& folder);
FigureScript unrolled_figure(const Raster& image, const std::vector<TargetMark>& marks, const std::string& title,
                             int width, int height);
FigureScript section_figure(const CrossSection& section);

}  // namespace tmls::report

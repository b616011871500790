#pragma once
// The look every plot of the report shares (gnuplot commands after the terminal line)
// and the colours the HTML legends name (docs/report.md).

namespace tmls::report {

inline constexpr const char* kPlotStyle =
    "set grid lc rgb '#d9d9d9' lw 1\n"
    "set border lc rgb '#404040'\n"
    "set key opaque box lc rgb '#bbbbbb' samplen 2 spacing 1.1 font ',11'\n"
    "set tics font ',11'\n"
    "set datafile missing 'NaN'\n"
    // No floating-point trap set up again around each expression of a `using` spec
    // (two signal calls and a signal mask each): the error states' bands, 1:($2-$3):($2+$3)
    // over 14 panels, took 25 000 such calls and more than half of their plot's time.
    // The SVG is the same; floating-point exceptions are masked on the systems we run on.
    "set datafile nofpe_trap\n";

inline constexpr const char* kColourHorizontal = "#1f5fa8";  // lateral / horizontal, the corrected trajectory
inline constexpr const char* kColourVertical = "#d95f02";

}  // namespace tmls::report

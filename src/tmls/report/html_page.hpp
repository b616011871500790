#pragma once
// Small HTML helpers of the report: escaping and number formatting.
#include <string>
#include <string_view>

namespace tmls::report {

// Text for HTML content and attribute values: & < > " ' escaped.
std::string html_escape(std::string_view text);

// A number with `decimals` digits, or an en dash when not finite.
std::string number_or_dash(double value, int decimals);

// Metres as millimetres with one decimal ("12.3"), dash when not finite.
std::string mm(double metres);

// The report's style sheet and its browser-test error hook (html_report.cpp), shared
// with the other pages (compare.html).
const char* report_css();
const char* report_error_hook();

}  // namespace tmls::report

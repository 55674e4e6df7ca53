#pragma once
// `centridem report DIR`: one self-contained HTML page of a sweep folder (figures embedded
// as base64 PNG, the results table, the exponents, the failures, the sweep and its base case).
#include <filesystem>
#include <string>

namespace centridem::sweep {

std::string base64(const std::string& bytes);
std::string html_escape(const std::string&);

// Writes DIR/report.html from the files collect() and tools/plot_study.py leave in DIR.
std::filesystem::path write_report(const std::filesystem::path& dir);

}  // namespace centridem::sweep

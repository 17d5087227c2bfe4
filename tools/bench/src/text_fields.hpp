#pragma once
// Splits a row of a whitespace-separated text file (TUM, COLMAP's .txt model) into fields.

#include <string_view>
#include <vector>

namespace geoposed::bench {

/// The fields of `row`, separated by runs of spaces, tabs or a carriage return (a CRLF
/// file's line end); no empty fields. The views point into `row`.
inline std::vector<std::string_view> fields_of(std::string_view row) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  const auto blank = [&](std::size_t k) {
    return row[k] == ' ' || row[k] == '\t' || row[k] == '\r';
  };
  while (i < row.size()) {
    while (i < row.size() && blank(i)) ++i;
    const std::size_t start = i;
    while (i < row.size() && !blank(i)) ++i;
    if (i > start) out.push_back(row.substr(start, i - start));
  }
  return out;
}

}  // namespace geoposed::bench

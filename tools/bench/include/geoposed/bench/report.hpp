#pragma once
// The bench's output: JSON (schema in docs/bench.md) and a readable table.
// Numbers that could not be computed (no data) are JSON null and "-" in tables.

#include <nlohmann/json.hpp>
#include <string>

#include "geoposed/bench/batch.hpp"
#include "geoposed/bench/evaluate.hpp"

namespace geoposed::bench {

inline constexpr int kReportSchemaVersion = 1;

nlohmann::ordered_json to_json(const RunReport& report);
nlohmann::ordered_json to_json(const BatchReport& report);

std::string format_table(const RunReport& report);
std::string format_table(const BatchReport& report);
/// One line per scenario and profile: filter and GNSS-only ATE, their ratio (mean, max),
/// vertical, tilt, yaw, ANEES (position, full) and position coverage. The end of
/// format_table(BatchReport).
std::string format_summary(const BatchReport& report);

}  // namespace geoposed::bench

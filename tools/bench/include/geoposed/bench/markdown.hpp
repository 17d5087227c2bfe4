#pragma once
// The bench's reports as Markdown (GitHub-flavoured pipe tables) a person can paste into
// an issue or docs/BENCHMARKS.md; the same numbers as the JSON. "-" where the JSON has
// null. Written as bench.md beside the JSON (docs/bench.md, "Reports").

#include <nlohmann/json.hpp>
#include <string>

#include "geoposed/bench/batch.hpp"
#include "geoposed/bench/evaluate.hpp"
#include "geoposed/bench/pairs.hpp"

namespace geoposed::bench {

std::string format_markdown(const PairsReport& report);
std::string format_markdown(const RunReport& report);
std::string format_markdown(const BatchReport& report);

/// The JSON of a two-file comparison (schema "geoposed-bench-pairs"; docs/bench.md).
nlohmann::ordered_json to_json(const PairsReport& report);
/// The readable table printed on stdout.
std::string format_table(const PairsReport& report);

}  // namespace geoposed::bench

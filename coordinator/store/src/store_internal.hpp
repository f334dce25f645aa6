#pragma once
// Helpers shared by the Store's source files.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sprout/store/database.hpp"

namespace sprout::store::detail {

// "WHERE" clause selecting the jobs of the sweep named by parameter ?1.
inline constexpr std::string_view kSweepJobsWhere =
    "WHERE key IN (SELECT m.job FROM sweep_jobs m JOIN sweeps s ON s.id = m.sweep WHERE s.name = ?1)";

// A file: URI for `path` (percent-encoding '%', '?' and '#'), with mode=ro when read_only. ":memory:" is kept.
std::string file_uri(const std::string& path, bool read_only);

// A nullable column as an optional (the read API keeps SQL's NULL as "absent").
inline std::optional<std::int64_t> optional_int(const Statement& q, int column) {
  return q.is_null(column) ? std::nullopt : std::optional<std::int64_t>(q.column_int(column));
}
inline std::optional<double> optional_double(const Statement& q, int column) {
  return q.is_null(column) ? std::nullopt : std::optional<double>(q.column_double(column));
}

// Column 0 of each remaining row, as text.
inline std::vector<std::string> first_column_texts(Query& q) {
  std::vector<std::string> out;
  while (q->step()) out.push_back(q->column_text(0));
  return out;
}

}  // namespace sprout::store::detail

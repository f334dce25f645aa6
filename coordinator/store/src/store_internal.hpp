#pragma once
// Helpers shared by the Store's source files.
#include <bit>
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

// The actors' arrays are blobs of little-endian doubles: bound by bind_doubles, read back by column_doubles.
inline void bind_doubles(Statement& s, int index, const std::vector<double>& xs) {
  if constexpr (std::endian::native == std::endian::little) {
    s.bind_blob(index, xs.data(), xs.size() * sizeof(double));
  } else {
    std::vector<unsigned char> bytes(xs.size() * sizeof(double));
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const auto u = std::bit_cast<std::uint64_t>(xs[i]);
      for (int b = 0; b < 8; ++b) bytes[i * 8 + b] = static_cast<unsigned char>(u >> (8 * b));
    }
    s.bind_blob(index, bytes.data(), bytes.size());
  }
}
inline std::vector<double> column_doubles(const Statement& q, int column) {
  const std::vector<unsigned char> bytes = q.column_blob(column);
  std::vector<double> out(bytes.size() / sizeof(double));
  for (std::size_t i = 0; i < out.size(); ++i) {
    std::uint64_t u = 0;
    for (int b = 0; b < 8; ++b) u |= static_cast<std::uint64_t>(bytes[i * 8 + b]) << (8 * b);
    out[i] = std::bit_cast<double>(u);
  }
  return out;
}

// Column 0 of each remaining row, as text.
inline std::vector<std::string> first_column_texts(Query& q) {
  std::vector<std::string> out;
  while (q->step()) out.push_back(q->column_text(0));
  return out;
}

}  // namespace sprout::store::detail

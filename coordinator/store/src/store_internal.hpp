#pragma once
// Helpers shared by the Store's source files.
#include <string>
#include <string_view>

namespace sprout::store::detail {

// "WHERE" clause selecting the jobs of the sweep named by parameter ?1.
inline constexpr std::string_view kSweepJobsWhere =
    "WHERE key IN (SELECT m.job FROM sweep_jobs m JOIN sweeps s ON s.id = m.sweep WHERE s.name = ?1)";

// A file: URI for `path` (percent-encoding '%', '?' and '#'), with mode=ro when read_only. ":memory:" is kept.
std::string file_uri(const std::string& path, bool read_only);

}  // namespace sprout::store::detail

#pragma once
// The JSON form of a job result (PROTOCOL.md "Result"): curves stored column-wise, doubles printed so that they
// read back bit for bit. All functions are thread-safe.
#include <string>

#include <nlohmann/json.hpp>

#include "sprout/protocol/result.hpp"

namespace sprout::protocol {

// The JSON form of `result`. Non-finite reals are written as the strings "NaN", "Infinity", "-Infinity".
// No throw beyond std::bad_alloc.
nlohmann::json to_json(const JobResult& result);

// Reads a result written by to_json: parse_job_result(to_json(r), ...) == r (NaN aside, which compares unequal).
// Throws util::InputError naming `source_name`, the JSON path, the value and what was expected on a missing or
// unknown key, a wrong type, columns of unequal length, or an inconsistent status.
JobResult parse_job_result(const nlohmann::json& j, const std::string& source_name);

}  // namespace sprout::protocol

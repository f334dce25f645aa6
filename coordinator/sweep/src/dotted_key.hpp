#pragma once
// Dotted keys (internal to sprout_sweep): "env.params.max_steps" addresses a node of the job spec JSON.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "reader.hpp"

namespace sprout::sweep::detail {

// The segments of a dotted key; throws InputError at `at` unless it is names ([A-Za-z0-9_]+) joined by dots.
std::vector<std::string> split_dotted_key(const std::string& key, const At& at);

// The JSON pointer of a dotted key: "env.params.max_steps" -> "/env/params/max_steps". No throw (a key already
// checked by split_dotted_key).
std::string dotted_to_pointer(const std::string& key);

// Whether pointer `prefix` is `path` or one of its ancestors ("/env" of "/env/params/x"; "" of everything).
bool pointer_is_prefix(const std::string& prefix, const std::string& path);

// Sets the node at dotted `key` of `doc` to `value`, creating objects for absent or null nodes on the way.
// Throws InputError at `at` (the assignment's sweep file path) when a node on the way is neither an object nor
// null.
void assign_dotted(nlohmann::json& doc, const std::string& key, const nlohmann::json& value, const At& at);

// The node of `doc` at JSON pointer `pointer`, or nullptr when there is none. No throw.
const nlohmann::json* find_pointer(const nlohmann::json& doc, const std::string& pointer);

}  // namespace sprout::sweep::detail

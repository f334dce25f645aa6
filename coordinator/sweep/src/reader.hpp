#pragma once
// Strict reading of sweep files: sprout_protocol's reader (sprout/protocol/json_read.hpp) under the sweep's
// names, with an object reader that names the object it reads ("block", "plans") and never takes null for {}.
#include <string>

#include "sprout/protocol/json_read.hpp"

namespace sprout::sweep::detail {

using nlohmann::json;
using At = protocol::detail::Where;
using protocol::detail::fail;
using protocol::detail::read_array;
using protocol::detail::read_bool;
using protocol::detail::read_integer;
using protocol::detail::read_string;
using protocol::detail::show;
using protocol::detail::type_name;

class ObjectReader : public protocol::detail::ObjectReader {
 public:
  // Throws InputError unless `value` is an object; `what` names it in messages.
  ObjectReader(const json& value, At at, std::string what);
  // Throws InputError on the first key (sorted) never looked up, listing the known ones.
  void finish() const { protocol::detail::ObjectReader::finish(what_); }

 private:
  std::string what_;
};

}  // namespace sprout::sweep::detail

#pragma once
// The page's files (coordinator/dashboard/web/), built into the executable by embed_web.cmake: the dashboard
// needs no source tree and cannot serve a file that was not reviewed with the code.
#include <string_view>
#include <vector>

namespace sprout::dashboard {

struct Asset {
  const char* route;  // the request path as an httplib pattern ("/", "/app\\.js")
  const char* type;   // Content-Type
  std::string_view body;
};

const std::vector<Asset>& web_assets();

}  // namespace sprout::dashboard

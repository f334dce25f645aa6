#pragma once
// The env catalogue: what the coordinator knows of each env without linking ODE (names, dims, limb groups,
// parameters with defaults and bounds). Data only. A test checks every real env against its entry.
#include <map>
#include <string>
#include <vector>

namespace sprout::protocol {

struct CatalogueParam {
  enum class Kind { real, integer, boolean };
  std::string name;
  Kind kind = Kind::real;
  double default_value = 0.0;
  double min = 0.0;
  double max = 0.0;
  std::string doc;
};

struct CatalogueLimbGroup {
  std::string name;
  std::vector<int> state;
  std::vector<int> action;
};

struct CatalogueEntry {
  std::string name;
  int obs_dim = 0;
  int action_dim = 0;
  std::vector<std::string> observation_names;
  std::vector<std::string> action_names;
  std::vector<CatalogueLimbGroup> limb_groups;
  std::vector<CatalogueParam> params;
  // When non-empty, the integer parameter that sets obs_dim (action_dim); the fields above are its default.
  std::string obs_dim_param;
  std::string action_dim_param;
  // For an env whose dims follow its parameters: its names and limb groups under them (every parameter given).
  // The env and the coordinator both take them from here (resolved_entry); the fields above are the default's.
  void (*shape)(const std::map<std::string, double>& params, CatalogueEntry& entry) = nullptr;
};

// The observation and action sizes of an env with given parameters.
struct EnvDims {
  int obs_dim = 0;
  int action_dim = 0;
};

// Every env the system knows, in a stable order.
const std::vector<CatalogueEntry>& env_catalogue();
// The entry of `name`, or nullptr.
const CatalogueEntry* find_catalogue_entry(const std::string& name);
// The dims of `entry` under `params` (a missing parameter takes its default). No throw.
EnvDims resolved_dims(const CatalogueEntry& entry, const std::map<std::string, double>& params);
// `entry` as it is under `params` (a missing parameter takes its default): dims, names and limb groups of the env
// make_env builds with them. The entry itself for an env of fixed dims.
CatalogueEntry resolved_entry(const CatalogueEntry& entry, const std::map<std::string, double>& params);

}  // namespace sprout::protocol

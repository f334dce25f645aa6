#pragma once
// The env catalogue: what the coordinator knows of each env without linking ODE (names, dims, limb groups,
// parameters with defaults and bounds). Data only. A test checks every real env against its entry.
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
  double total_mass = 0.0;
};

// Every env the system knows, in a stable order.
const std::vector<CatalogueEntry>& env_catalogue();
// The entry of `name`, or nullptr.
const CatalogueEntry* find_catalogue_entry(const std::string& name);

}  // namespace sprout::protocol

// Catalogue entries of the test envs (point_mass, dummy): the one source of their parameters, names and limb
// groups. Their dims follow a parameter, so each has a shape function that both the env and the coordinator use
// (resolved_entry).
#include "catalogue_entries.hpp"

namespace sprout::protocol::detail {
namespace {
using K = CatalogueParam::Kind;
}

// point_mass under `params`: dims x0.., push0.., a group per dim and the two halves (the first half the larger).
void point_mass_shape(const std::map<std::string, double>& params, CatalogueEntry& e) {
  const int dims = static_cast<int>(params.at("dims"));
  e.obs_dim = e.action_dim = dims;
  e.observation_names.clear();
  e.action_names.clear();
  e.limb_groups.clear();
  std::vector<int> first, second;
  for (int i = 0; i < dims; ++i) {
    e.observation_names.push_back("x" + std::to_string(i));
    e.action_names.push_back("push" + std::to_string(i));
    e.limb_groups.push_back({"dim" + std::to_string(i), {i}, {i}});
    (i < (dims + 1) / 2 ? first : second).push_back(i);
  }
  e.limb_groups.push_back({"first_half", first, first});
  if (!second.empty()) e.limb_groups.push_back({"second_half", second, second});
}

CatalogueEntry point_mass_entry() {
  CatalogueEntry e;
  e.name = "point_mass";
  e.obs_dim_param = "dims";
  e.action_dim_param = "dims";
  e.shape = point_mass_shape;
  e.params = {
      {"dims", K::integer, 4, 1, 64, "number of dimensions (obs_dim = action_dim = dims)"},
      {"max_steps", K::integer, 50, 1, 1e6, "episode length in steps (time limit, truncates)"},
      {"step_size", K::real, 0.1, 1e-6, 1.0, "displacement per unit action"},
      {"target", K::real, 0.5, -1.0, 1.0, "target position of every dim"},
      {"control_cost", K::real, 0.0, 0.0, 100.0, "weight of the control cost term"},
      {"wall", K::boolean, 0, 0, 1, "touching |x| = 1 is absorbing with reward -100"},
  };
  return resolved_entry(e, {});  // the fields of the default (4 dims)
}

// dummy under `params`: o0.., a0.. and one group of every dim.
void dummy_shape(const std::map<std::string, double>& params, CatalogueEntry& e) {
  e.obs_dim = static_cast<int>(params.at("obs_dim"));
  e.action_dim = static_cast<int>(params.at("action_dim"));
  e.observation_names.clear();
  e.action_names.clear();
  CatalogueLimbGroup all{"all", {}, {}};
  for (int i = 0; i < e.obs_dim; ++i) e.observation_names.push_back("o" + std::to_string(i)), all.state.push_back(i);
  for (int i = 0; i < e.action_dim; ++i) e.action_names.push_back("a" + std::to_string(i)), all.action.push_back(i);
  e.limb_groups = {all};
}

CatalogueEntry dummy_entry() {
  CatalogueEntry e;
  e.name = "dummy";
  e.obs_dim_param = "obs_dim";
  e.action_dim_param = "action_dim";
  e.shape = dummy_shape;
  e.params = {
      {"steps", K::integer, 10, 1, 1e6, "episode length in steps"},
      {"obs_dim", K::integer, 2, 1, 1024, "observation size"},
      {"action_dim", K::integer, 1, 1, 1024, "action size"},
  };
  return resolved_entry(e, {});
}

}  // namespace sprout::protocol::detail

// Catalogue entries of the test envs (point_mass, dummy): the one source of their parameters. Their names and
// groups depend on their dims parameter, so envs/ computes them; tests/envs/catalogue_test.cpp checks the default.
#include "catalogue_entries.hpp"

namespace sprout::protocol::detail {
namespace {
using K = CatalogueParam::Kind;
}

CatalogueEntry point_mass_entry() {
  // Dims vary with the `dims` parameter; the entry describes the default (4 dims).
  CatalogueEntry e;
  e.name = "point_mass";
  e.obs_dim = 4;
  e.action_dim = 4;
  e.obs_dim_param = "dims";
  e.action_dim_param = "dims";
  for (int i = 0; i < 4; ++i) {
    e.observation_names.push_back("x" + std::to_string(i));
    e.action_names.push_back("push" + std::to_string(i));
    e.limb_groups.push_back({"dim" + std::to_string(i), {i}, {i}});
  }
  e.limb_groups.push_back({"first_half", {0, 1}, {0, 1}});
  e.limb_groups.push_back({"second_half", {2, 3}, {2, 3}});
  e.params = {
      {"dims", K::integer, 4, 1, 64, "number of dimensions (obs_dim = action_dim = dims)"},
      {"max_steps", K::integer, 50, 1, 1e6, "episode length in steps (time limit, truncates)"},
      {"step_size", K::real, 0.1, 1e-6, 1.0, "displacement per unit action"},
      {"target", K::real, 0.5, -1.0, 1.0, "target position of every dim"},
      {"control_cost", K::real, 0.0, 0.0, 100.0, "weight of the control cost term"},
      {"wall", K::boolean, 0, 0, 1, "touching |x| = 1 is absorbing with reward -100"},
  };
  return e;
}

CatalogueEntry dummy_entry() {
  CatalogueEntry e;
  e.name = "dummy";
  e.obs_dim = 2;
  e.action_dim = 1;
  e.obs_dim_param = "obs_dim";
  e.action_dim_param = "action_dim";
  e.observation_names = {"o0", "o1"};
  e.action_names = {"a0"};
  e.limb_groups = {{"all", {0, 1}, {0}}};
  e.params = {
      {"steps", K::integer, 10, 1, 1e6, "episode length in steps"},
      {"obs_dim", K::integer, 2, 1, 1024, "observation size"},
      {"action_dim", K::integer, 1, 1, 1024, "action size"},
  };
  return e;
}

}  // namespace sprout::protocol::detail

// Catalogue entries of the ODE envs (half_cheetah, humanoid). Kept equal to envs/ by a test.
#include "catalogue_entries.hpp"

namespace sprout::protocol::detail {

CatalogueEntry half_cheetah_entry() {
  CatalogueEntry e;
  e.name = "half_cheetah";
  e.obs_dim = 18;
  e.action_dim = 6;
  return e;  // filled in with the env (issue 3)
}

CatalogueEntry humanoid_entry() {
  CatalogueEntry e;
  e.name = "humanoid";
  e.obs_dim = 45;
  e.action_dim = 17;
  return e;  // filled in with the env (issue 3)
}

}  // namespace sprout::protocol::detail

#pragma once
// One function per env entry (internal to sprout_protocol); catalogue.cpp lists them.
#include "sprout/protocol/catalogue.hpp"

namespace sprout::protocol::detail {
CatalogueEntry point_mass_entry();
CatalogueEntry dummy_entry();
CatalogueEntry half_cheetah_entry();  // catalogue_ode.cpp
CatalogueEntry humanoid_entry();      // catalogue_ode.cpp
}  // namespace sprout::protocol::detail

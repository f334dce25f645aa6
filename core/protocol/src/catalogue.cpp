#include "sprout/protocol/catalogue.hpp"

#include "catalogue_entries.hpp"

namespace sprout::protocol {

const std::vector<CatalogueEntry>& env_catalogue() {
  static const std::vector<CatalogueEntry> entries = {detail::point_mass_entry(), detail::dummy_entry(),
                                                      detail::half_cheetah_entry(), detail::humanoid_entry()};
  return entries;
}

const CatalogueEntry* find_catalogue_entry(const std::string& name) {
  for (const auto& e : env_catalogue())
    if (e.name == name) return &e;
  return nullptr;
}

}  // namespace sprout::protocol

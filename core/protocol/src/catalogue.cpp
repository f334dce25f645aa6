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

EnvDims resolved_dims(const CatalogueEntry& entry, const std::map<std::string, double>& params) {
  const auto value_of = [&](const std::string& param, int fallback) {
    if (param.empty()) return fallback;
    if (const auto it = params.find(param); it != params.end()) return static_cast<int>(it->second);
    for (const auto& p : entry.params)
      if (p.name == param) return static_cast<int>(p.default_value);
    return fallback;
  };
  return {value_of(entry.obs_dim_param, entry.obs_dim), value_of(entry.action_dim_param, entry.action_dim)};
}

CatalogueEntry resolved_entry(const CatalogueEntry& entry, const std::map<std::string, double>& params) {
  CatalogueEntry out = entry;
  if (!entry.shape) return out;
  std::map<std::string, double> all = params;
  for (const auto& p : entry.params) all.emplace(p.name, p.default_value);
  entry.shape(all, out);
  return out;
}

}  // namespace sprout::protocol

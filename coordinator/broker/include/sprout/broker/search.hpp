#pragma once
// The coordinator's side of a successive-halving search (sweep::Halving, report::promotions): from the stored
// results of a sweep's halving blocks, the configurations to admit to their next rung, whose seeds' jobs it adds to
// the sweep with the budget of that rung and the checkpoint of the rung before. The decisions depend only on what
// is stored (results, and the rungs already added), so a restarted coordinator makes the same ones.
#include <cstddef>
#include <string>

#include "sprout/store/store.hpp"

namespace sprout::broker {

// Adds the next-rung jobs that the sweep's results promote now; returns how many. Nothing for a sweep without a
// halving block. Throws util::InputError when the stored sweep source does not parse.
std::size_t advance_search(store::Store& store, const std::string& sweep, double now);

}  // namespace sprout::broker

// The eight symmetries of the square (the dihedral group D4) acting on a scenario's
// coordinates. Distances, deadlines, the fleet and the node numbering are unchanged, so
// a plan (robot, node decisions) for a transformed scenario is a plan for the original
// one, up to the rounding of the transformed coordinates (flown again there to be exact).
#pragma once

#include "mrta/sim/scenario.h"

namespace mrta::sim {

/// Number of symmetries; symmetry 0 is the identity.
constexpr int kSquareSymmetries = 8;

/// `scenario` with every point (depot and tasks) mapped by symmetry s in 0..7: bit 0
/// flips x (x -> width - x), bit 1 flips y, bit 2 then swaps x and y, and the area's
/// width and height with them (so a rectangle stays a valid area). Releases, losses and
/// the name are kept. Throws std::invalid_argument for s outside 0..7.
Scenario TransformScenario(const Scenario& scenario, int symmetry);

}  // namespace mrta::sim

#include "mrta/sim/symmetry.h"

#include <stdexcept>
#include <string>
#include <utility>

namespace mrta::sim {

Scenario TransformScenario(const Scenario& scenario, int symmetry) {
  if (symmetry < 0 || symmetry >= kSquareSymmetries) {
    throw std::invalid_argument("symmetry " + std::to_string(symmetry) + " is not in 0..7");
  }
  Scenario out = scenario;
  const bool flipX = symmetry & 1, flipY = symmetry & 2, swap = symmetry & 4;
  auto map = [&](double* x, double* y) {
    if (flipX) *x = scenario.widthKm - *x;
    if (flipY) *y = scenario.heightKm - *y;
    if (swap) std::swap(*x, *y);
  };
  map(&out.depotX, &out.depotY);
  for (Task& t : out.tasks) map(&t.x, &t.y);
  if (swap) std::swap(out.widthKm, out.heightKm);
  return out;
}

}  // namespace mrta::sim

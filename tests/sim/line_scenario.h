// The hand-made scenarios of the dynamic-mission tests (test_dynamic, test_restrict).
#pragma once

#include <vector>

#include "mrta/sim/scenario.h"

namespace mrta::sim::test {

/// A 10 x 10 km area, the depot at (0, 0), speed 1 km/h (so times are distances), range
/// 20 km, capacity 5: a task placed on the x axis at distance d is reached at time d.
inline Scenario Line(int robots, const std::vector<Task>& tasks) {
  Scenario s;
  s.widthKm = s.heightKm = 10;
  s.depotX = s.depotY = 0;
  s.fleet.robots = robots;
  s.fleet.rangeKm = 20;
  s.fleet.capacity = 5;
  s.fleet.speedKmh = 1;
  s.tasks = tasks;
  return s;
}

}  // namespace mrta::sim::test

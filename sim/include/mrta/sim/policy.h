// Policies: anything that picks the next node for the robot deciding now.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mrta/sim/mission.h"
#include "mrta/sim/rng.h"

namespace mrta::sim {

/// Decides one robot at a time. A policy sees the whole Mission state (time, every
/// robot's node, arrival, range and payload, every task's state) and Mask(); in a dynamic
/// mission only the known tasks (Mission::Known) and the robots not lost.
/// Instances are used by one thread at a time; Clone() gives one per thread.
class Policy {
 public:
  virtual ~Policy() = default;
  /// Display name, e.g. "edf" or "cam:assets/policies/cam.bin".
  virtual std::string Name() const = 0;
  /// Called once when a mission starts (at t = 0), before the first Choose(), with the
  /// mission's own random stream. Network policies encode the scenario here.
  virtual void Begin(const Mission& mission, Rng& rng) {
    (void)mission;
    (void)rng;
  }
  /// Begin() in pieces, for callers that spread long work over time (the web page's
  /// frames): called instead of Begin(), again and again until it returns true, each call
  /// a bounded piece of Begin's work (a network encodes one attention head at a time); the
  /// policy is then as Begin() leaves it, with the same `mission` and `rng` each call.
  /// The default runs Begin() whole.
  virtual bool BeginStep(const Mission& mission, Rng& rng) {
    Begin(mission, rng);
    return true;
  }
  /// Returns a feasible node for mission.Robot(). `rng` is the mission's own stream.
  virtual int Choose(const Mission& mission, Rng& rng) = 0;
  /// An independent copy with the same configuration.
  virtual std::unique_ptr<Policy> Clone() const = 0;
};

/// Names accepted by MakeClassicalPolicy, in table order.
std::vector<std::string> ClassicalPolicyNames();

/// One-line description of a classical policy (for --help and the UI).
std::string DescribeClassicalPolicy(const std::string& name);

/// "random", "feas-rnd", "edf", "nearest", "slack"; nullptr for an unknown name.
std::unique_ptr<Policy> MakeClassicalPolicy(const std::string& name);

/// Helper for rules that choose among tasks the robot reaches before their deadline:
/// true if task `node` is feasible and the deciding robot would arrive before t_k.
bool ReachableInTime(const Mission& mission, int node);

/// When robot `robot` would reach task `node` flying straight from its destination (its
/// current node once arrived) when it arrives there: its arrival plus that flight, if it
/// is at the depot or has a kit left and its range after its current leg (full at the
/// depot) covers the flight and home; +infinity if not, or if the robot is lost. O(1).
double StraightArrivalH(const Mission& mission, int robot, int node);

/// The `slack` policy's rival test (also the `rivals` network feature): true if another
/// robot would reach task `node` straight (StraightArrivalH) before `arrivalH` (the
/// deciding robot's arrival there, NowH() plus its flight, which the caller has at hand)
/// and before the task's deadline. O(R).
bool AnotherRobotSooner(const Mission& mission, int node, double arrivalH);

/// The `slack` policy's score of task `node` for the deciding robot, in hours (lower is
/// better): deadline + travel time, + 0.1 h if AnotherRobotSooner. `travelH` is the
/// robot's flight there. The policy takes the lowest among the tasks it reaches in time.
double SlackScoreH(const Mission& mission, int node, double travelH);

}  // namespace mrta::sim

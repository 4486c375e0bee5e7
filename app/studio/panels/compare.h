// The policy comparison (a tab of the Details window): every policy of the list (and
// best-of-K for the networks, and the training snapshot) flown on the scenario on a job,
// a few milliseconds of flying per slice; a sortable table of the results as they
// arrive; "view" pins a row's mission on the map.
#pragma once

#include <memory>
#include <vector>

#include "live/job.h"
#include "studio_model.h"

namespace mrta::studio {

class ComparePanel {
 public:
  /// Starts a comparison on the current scenario (unless one is running).
  void Start(const StudioModel& model);
  /// A comparison is running.
  bool Busy() const { return m_job.Busy(); }
  /// Stops a running comparison after the policy being flown.
  void Cancel() { m_job.Cancel(); }
  /// Draws the tab's content into the current window.
  void Draw(StudioModel& model);

 private:
  using Rows = std::vector<std::shared_ptr<const Plan>>;

  Rows m_rows;                 // the results so far, in the order flown
  int m_total = 0;             // policies to fly
  uint64_t m_revision = 0;     // the document revision compared
  bool m_withBestOf = true;    // also fly best-of-K for the networks
  Job<Rows> m_job;             // declared last: stops before the rest goes
};

}  // namespace mrta::studio

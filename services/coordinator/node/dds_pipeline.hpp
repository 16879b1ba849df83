#pragma once
// The coordinator's Pipeline over DDS: requests go out as messages, and each call waits (bounded)
// for the replies that name its scan sequence or request id. Every reply is validated by the
// typed readers before it gets here; the rest of the checks (ids, versions) are done here.

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "vantage/coordinator/pipeline.hpp"
#include "vantage/core/view_method.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/kinematics/arm_model.hpp"

namespace vantage::coordinator {

struct DdsPipelineOptions {
  std::string run_id;
  ViewMethod method = ViewMethod::kPaper;  ///< view planner
  std::filesystem::path out_dir;       ///< per-view model clouds go to <out>/model/views/
  double discovery_timeout_s = 20.0;   ///< wait for every service to be matched at start
  double discovery_settle_s = 1.0;     ///< once every input is connected, this long for the writers to see their readers
  /// The first request id: a coordinator started again begins past every id the one before it
  /// used (the sensor ignores a request id it has answered).
  std::uint64_t first_request_id = 1;
};

class DdsPipeline : public Pipeline {
 public:
  DdsPipeline(dds::Participant& participant, DdsPipelineOptions options, const kinematics::ArmModel* arm);
  ~DdsPipeline() override;

  /// Waits until the services' readers and writers are matched (bounded); the error lists the missing.
  Expected<void> wait_for_services(Seconds timeout);

  Expected<Joints> joints(Seconds timeout) override;
  /// The joints once the arm is at rest: its status not busy for 1 s on end (a coordinator started
  /// again finds the arm finishing the motion the one before it sent), read after that.
  Expected<Joints> joints_at_rest(Seconds timeout);
  /// The highest scan sequence a service's status reports processed (0: none yet).
  std::uint64_t last_sequence_reported();
  Expected<ScanOutcome> scan(std::uint64_t sequence, Seconds timeout) override;
  Expected<ViewPlan> plan_views(const ScanOutcome& scan, int top_k, double near_radius_m, Seconds timeout) override;
  Expected<MotionPlan> plan_to_views(const Joints& start, const std::vector<ViewCandidate>& candidates,
                                     std::uint64_t map_version, Seconds timeout) override;
  Expected<MotionPlan> plan_exploration(const Joints& start, const std::vector<ViewCandidate>& candidates,
                                        std::uint64_t map_version, Seconds timeout, ExploreWeights weights) override;
  Expected<MotionOutcome> execute(const Trajectory& trajectory, Seconds timeout) override;
  bool stop_requested() const override;

  /// Writes the model points received so far as a PLY (for ground-truth evaluation per view).
  Expected<void> save_model_cloud(const std::filesystem::path& file) const;
  std::size_t model_point_count() const;

 private:
  struct State;
  /// `explore` empty: plan to the candidates.
  Expected<MotionPlan> plan(const Joints& start, const std::vector<ViewCandidate>& candidates,
                            std::optional<ExploreWeights> explore,
                            std::uint64_t map_version, Seconds timeout);
  /// Takes every pending sample of every reader into the state.
  void pump();
  /// Pumps until `done()` or the timeout or a stop request; false on timeout/stop.
  template <typename Done>
  bool wait_until(Done&& done, Seconds timeout);

  dds::Participant& participant_;
  DdsPipelineOptions options_;
  const kinematics::ArmModel* arm_;
  std::unique_ptr<State> state_;
  std::uint64_t next_request_id_;
};

}  // namespace vantage::coordinator

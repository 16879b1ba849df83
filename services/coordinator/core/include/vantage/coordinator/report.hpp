#pragma once
// The run report: machine-readable JSON and one self-contained HTML page with the paper's
// Table I for this run, coverage against views, path lengths, collisions and model pictures.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vantage/coordinator/coordinator.hpp"
#include "vantage/coordinator/render.hpp"
#include "vantage/coordinator/report_view.hpp"

namespace vantage::coordinator {

/// Ground-truth quality of the model after one iteration (simulation only: the evaluator's output).
struct GroundTruthSample {
  double coverage = 0.0;             ///< fraction of surface samples with a model point within 5 mm
  double scannable_coverage = 0.0;   ///< the same over the samples some reachable pose can see
  double accuracy_mean_m = 0.0;
  double accuracy_p95_m = 0.0;
  /// The scannable surface facing down (a chair seat's underside: only a view from below sees it).
  int underside_points = 0;
  double underside_coverage = 0.0;
  double accuracy_far_fraction = 0.0;  ///< of the model's points, those more than 5 mm from the surface
};

/// The final model registered to the object (the protocol's accuracy "after registration"): the
/// model is anchored at the first scan's measured pose, which the arm's calibration error moves.
struct RegisteredModel {
  GroundTruthSample quality;
  double offset_m = 0.0;             ///< how far the model was off as a whole
  double offset_rad = 0.0;
};

struct ProcessExit {
  std::string name;
  int exit_code = 0;
  bool clean = false;                ///< exited by itself with code 0 after the stop signal
  int restarts = 0;                  ///< times the launcher started it again after it died (supervision)
};

/// The run's recording (run.mcap), as the MCAP reader found it.
struct RecordingSummary {
  std::string file;                 ///< relative to the run folder
  std::uint64_t bytes = 0;
  std::uint64_t messages = 0;
  std::uint32_t channels = 0;
  bool complete = true;             ///< has its summary; false: cut short (e.g. kill -9), counted by recovery
  std::string problem;              ///< why it could not be read or was cut ("" when fine)
  std::vector<std::pair<std::string, std::uint64_t>> topics;  ///< messages per topic, topic order
};

struct ReportInput {
  std::string run_id;
  std::string scene;
  std::string method = "paper";
  std::string sensor = "simulated (vantage_sensor_sim)";  ///< the range sensor that took the scans
  bool deterministic = false;  ///< run in deterministic mode (docs/deterministic.md)
  RunRecord run;
  std::vector<std::optional<GroundTruthSample>> ground_truth;  ///< per iteration, if evaluated
  std::optional<RegisteredModel> registered;                   ///< the final model, if evaluated
  /// Iterations whose scan was taken beneath the object, looking up (evaluator::beneath), if evaluated.
  std::optional<std::vector<int>> scans_beneath;
  std::vector<std::pair<std::string, Image>> pictures;         ///< caption, image
  std::vector<ProcessExit> processes;
  std::vector<std::pair<std::string, std::string>> outputs;    ///< label, relative path
  std::optional<RecordingSummary> recording;                   ///< when the run was recorded
  std::optional<View3D> view;                                  ///< what the 3D view draws (not in report.json)
};

/// The page's style sheet and the 3D view's script (three.js bundled with report.js), embedded
/// by the report tool at build time. Without a script the page has no 3D view; without a style
/// sheet it is unstyled.
struct ReportAssets {
  std::string_view css;
  std::string_view script;
};

/// The paper's Table I, seconds per iteration (Pentium 4, 3 GHz).
struct PaperStage {
  const char* name;
  double paper_s;
};
const std::vector<PaperStage>& paper_table();

/// Mean seconds per iteration of each Table I stage in `run`, in paper_table() order.
std::vector<double> stage_means(const RunRecord& run);

/// Writes report.json and report.html into `folder` (created if missing).
Expected<void> write_report(const ReportInput& input, const std::filesystem::path& folder, const ReportAssets& assets = {});

/// The HTML page alone (what report.html holds).
std::string report_html(const ReportInput& input, const ReportAssets& assets = {});

/// The views (1-based) an axis of `n` views labels: 1 and the multiples of a step of 1, 2, 5, 10,
/// 20, 25, 50, ... chosen so that at most `max_labels` are drawn.
std::vector<int> axis_ticks(int n, int max_labels = 16);

/// The run's progress in one line for the coordinator's heartbeat (its status detail, which
/// vantage_monitor shows): iteration, phase, coverage estimate, targets and the short reason.
std::string progress_line(const IterationRecord& r, int max_views);

/// The JSON text alone (also what report.json holds).
std::string report_json(const ReportInput& input);

/// Reads what report_json() wrote (the run, ground truth, processes, outputs; not the pictures),
/// so the coordinator can save its run and the report tool can add ground truth to it later.
Expected<ReportInput> parse_report_json(const std::string& text);

}  // namespace vantage::coordinator

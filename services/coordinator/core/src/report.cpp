#include "vantage/coordinator/report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <optional>
#include <nlohmann/json.hpp>

#include "report_detail.hpp"

namespace vantage::coordinator {

using nlohmann::json;
using report_detail::stage_value;

const std::vector<PaperStage>& paper_table() {
  static const std::vector<PaperStage> table = {
      {"Scanning", 25},          {"Registration / integration", 115}, {"NBV algorithm", 6},
      {"Update targets", 3},     {"Update octree (map) model", 129},  {"Update roadmap", 109},
      {"Path searching", 2},     {"Complete iteration", 455},
  };
  return table;
}

std::vector<double> stage_means(const RunRecord& run) {
  std::vector<double> means(paper_table().size(), 0.0);
  if (run.iterations.empty()) return means;
  for (const auto& r : run.iterations) {
    for (std::size_t s = 0; s < means.size(); ++s) means[s] += stage_value(r, s);
  }
  for (auto& m : means) m /= static_cast<double>(run.iterations.size());
  return means;
}

namespace {

// One iteration of report.json: its record, the view and trajectory, the ground truth when evaluated.
json iteration_json(const IterationRecord& r, const std::optional<GroundTruthSample>& gt) {
  json it = {{"iteration", r.iteration},         {"phase", std::string(to_string(r.phase))},
             {"scan_sequence", r.scan_sequence}, {"targets", r.targets},
             {"coverage_estimate", r.coverage_estimate}, {"registered", r.registered},
             {"map_version", r.map_version},
             {"model_version", r.model_version}, {"modelling_scans_unfused", r.modelling_scans_unfused},
             {"note", r.note},                   {"scan_s", r.scan_s},
             {"registration_s", r.registration_s}, {"nbv_s", r.nbv_s},
             {"target_update_s", r.target_update_s}, {"map_update_s", r.map_update_s},
             {"roadmap_update_s", r.roadmap_update_s}, {"path_search_s", r.path_search_s},
             {"motion_s", r.motion_s},           {"iteration_s", r.iteration_s},
             {"planning_compute_s", r.planning_compute_s()}, {"moved", r.moved},
             {"joint_path_rad", r.joint_path_rad}, {"cartesian_path_m", r.cartesian_path_m}};
  if (r.moved) {
    const Eigen::Vector3d p = r.T_world_view.translation();
    const Eigen::Quaterniond q(r.T_world_view.linear());
    it["view_pose"] = {{"xyz", {p.x(), p.y(), p.z()}}, {"quat_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
  }
  if (!r.trajectory.points.empty()) {  // also the motion that collided or was rejected
    json traj = json::array();
    for (std::size_t k = 0; k < r.trajectory.points.size(); ++k) {
      const auto& q6 = r.trajectory.points[k];
      traj.push_back({{"t_s", r.trajectory.time_from_start_s.at(k)},
                      {"joints_rad", std::vector<double>(q6.begin(), q6.end())}});
    }
    it["trajectory"] = traj;
  }
  if (gt) {
    const auto& g = *gt;
    it["ground_truth"] = {{"coverage", g.coverage},
                          {"scannable_coverage", g.scannable_coverage},
                          {"accuracy_mean_m", g.accuracy_mean_m},
                          {"accuracy_p95_m", g.accuracy_p95_m},
                          {"accuracy_far_fraction", g.accuracy_far_fraction},
                          {"underside_points", g.underside_points},
                          {"underside_coverage", g.underside_coverage}};
  }
  return it;
}

// One iteration of report.json back; its ground truth, when there, into `gt`.
IterationRecord parse_iteration(const json& it, std::optional<GroundTruthSample>& gt) {
  IterationRecord r;
  r.iteration = it.at("iteration").get<int>();
  r.phase = it.at("phase").get<std::string>() == "exploration" ? Phase::kExploration : Phase::kModelling;
  r.scan_sequence = it.at("scan_sequence").get<std::uint64_t>();
  r.targets = it.at("targets").get<int>();
  r.coverage_estimate = it.at("coverage_estimate").get<double>();
  r.registered = it.at("registered").get<bool>();
  r.map_version = it.value("map_version", std::uint64_t{0});
  r.model_version = it.at("model_version").get<std::uint64_t>();
  r.modelling_scans_unfused = it.at("modelling_scans_unfused").get<int>();
  r.note = it.at("note").get<std::string>();
  r.scan_s = it.at("scan_s").get<double>();
  r.registration_s = it.at("registration_s").get<double>();
  r.nbv_s = it.at("nbv_s").get<double>();
  r.target_update_s = it.at("target_update_s").get<double>();
  r.map_update_s = it.at("map_update_s").get<double>();
  r.roadmap_update_s = it.at("roadmap_update_s").get<double>();
  r.path_search_s = it.at("path_search_s").get<double>();
  r.motion_s = it.at("motion_s").get<double>();
  r.iteration_s = it.at("iteration_s").get<double>();
  r.moved = it.at("moved").get<bool>();
  r.joint_path_rad = it.at("joint_path_rad").get<double>();
  r.cartesian_path_m = it.at("cartesian_path_m").get<double>();
  if (it.contains("view_pose")) {
    const auto xyz = it["view_pose"].at("xyz").get<std::vector<double>>();
    const auto q = it["view_pose"].at("quat_wxyz").get<std::vector<double>>();
    r.T_world_view = geometry::Pose::Identity();
    r.T_world_view.translation() = Eigen::Vector3d(xyz.at(0), xyz.at(1), xyz.at(2));
    r.T_world_view.linear() = Eigen::Quaterniond(q.at(0), q.at(1), q.at(2), q.at(3)).normalized().toRotationMatrix();
  }
  if (it.contains("trajectory")) {
    for (const auto& p : it["trajectory"]) {
      const auto q6 = p.at("joints_rad").get<std::vector<double>>();
      Joints joints;
      for (int k = 0; k < kNumJoints; ++k) joints[k] = q6.at(static_cast<std::size_t>(k));
      r.trajectory.points.push_back(joints);
      r.trajectory.time_from_start_s.push_back(p.at("t_s").get<double>());
    }
  }
  if (it.contains("ground_truth")) {
    const auto& g = it["ground_truth"];
    gt = GroundTruthSample{g.at("coverage").get<double>(),        g.at("scannable_coverage").get<double>(),
                           g.at("accuracy_mean_m").get<double>(), g.at("accuracy_p95_m").get<double>(),
                           g.value("underside_points", 0),        g.value("underside_coverage", 0.0),
                           g.value("accuracy_far_fraction", 0.0)};
  }
  return r;
}

}  // namespace

std::string report_json(const ReportInput& in) {
  json j;
  j["run_id"] = in.run_id;
  j["scene"] = in.scene;
  j["method"] = in.method;
  j["sensor"] = in.sensor;
  j["deterministic"] = in.deterministic;
  j["termination"] = in.run.termination;
  j["aborted"] = in.run.aborted;
  j["views"] = in.run.iterations.size();
  j["collisions"] = in.run.collisions;
  j["registration_failures"] = in.run.registration_failures;
  j["exploration_views"] = in.run.exploration_views;
  j["scans_never_fused"] = in.run.scans_never_fused;
  j["modelling_scans"] = in.run.modelling_scans;
  j["modelling_scans_unfused"] = in.run.modelling_scans_unfused;
  j["model_stalled"] = in.run.model_stalled;
  j["total_s"] = in.run.total_s;
  json table = json::array();
  const auto means = stage_means(in.run);
  for (std::size_t s = 0; s < means.size(); ++s) {
    table.push_back({{"stage", paper_table()[s].name}, {"mean_s", means[s]}, {"paper_s", paper_table()[s].paper_s}});
  }
  j["table_i"] = table;
  double joint_path = 0.0, cartesian_path = 0.0, max_planning = 0.0;
  json iterations = json::array();
  for (std::size_t i = 0; i < in.run.iterations.size(); ++i) {
    const auto& r = in.run.iterations[i];
    joint_path += r.joint_path_rad;
    cartesian_path += r.cartesian_path_m;
    max_planning = std::max(max_planning, r.planning_compute_s());
    json it = iteration_json(r, i < in.ground_truth.size() ? in.ground_truth[i] : std::nullopt);
    iterations.push_back(it);
  }
  j["iterations"] = iterations;
  j["joint_path_rad"] = joint_path;
  j["cartesian_path_m"] = cartesian_path;
  j["max_planning_compute_s"] = max_planning;
  if (in.registered) {
    const auto& g = in.registered->quality;
    j["final_registered"] = {{"coverage", g.coverage},
                             {"scannable_coverage", g.scannable_coverage},
                             {"accuracy_mean_m", g.accuracy_mean_m},
                             {"accuracy_p95_m", g.accuracy_p95_m},
                            {"accuracy_far_fraction", g.accuracy_far_fraction},
                             {"underside_points", g.underside_points},
                             {"underside_coverage", g.underside_coverage},
                             {"offset_m", in.registered->offset_m},
                             {"offset_rad", in.registered->offset_rad}};
  }
  if (in.scans_beneath) j["scans_beneath_object"] = *in.scans_beneath;
  json processes = json::array();
  for (const auto& p : in.processes)
    processes.push_back({{"name", p.name}, {"exit_code", p.exit_code}, {"clean", p.clean}, {"restarts", p.restarts}});
  j["processes"] = processes;
  json outputs = json::object();
  for (const auto& [label, path] : in.outputs) outputs[label] = path;
  j["outputs"] = outputs;
  if (in.recording) {
    const auto& r = *in.recording;
    json topics = json::array();
    for (const auto& [topic, n] : r.topics) topics.push_back({{"topic", topic}, {"messages", n}});
    j["recording"] = {{"file", r.file},         {"bytes", r.bytes},       {"messages", r.messages},
                      {"channels", r.channels}, {"complete", r.complete}, {"problem", r.problem},
                      {"topics", topics}};
  }
  return j.dump(2);
}

Expected<ReportInput> parse_report_json(const std::string& text) {
  ReportInput in;
  try {
    const json j = json::parse(text);
    in.run_id = j.at("run_id").get<std::string>();
    in.scene = j.at("scene").get<std::string>();
    in.method = j.at("method").get<std::string>();
    in.sensor = j.value("sensor", in.sensor);
    in.deterministic = j.value("deterministic", false);
    in.run.termination = j.at("termination").get<std::string>();
    in.run.aborted = j.at("aborted").get<bool>();
    in.run.collisions = j.at("collisions").get<int>();
    in.run.registration_failures = j.at("registration_failures").get<int>();
    in.run.exploration_views = j.at("exploration_views").get<int>();
    in.run.scans_never_fused = j.at("scans_never_fused").get<int>();
    in.run.modelling_scans = j.at("modelling_scans").get<int>();
    in.run.modelling_scans_unfused = j.at("modelling_scans_unfused").get<int>();
    in.run.model_stalled = j.at("model_stalled").get<bool>();
    in.run.total_s = j.at("total_s").get<double>();
    for (const auto& it : j.at("iterations")) {
      std::optional<GroundTruthSample> gt;
      IterationRecord r = parse_iteration(it, gt);
      if (gt) {
        in.ground_truth.resize(in.run.iterations.size() + 1);
        in.ground_truth.back() = *gt;
      }
      in.run.iterations.push_back(r);
    }
    if (j.contains("final_registered")) {
      const auto& g = j["final_registered"];
      in.registered = RegisteredModel{
          GroundTruthSample{g.at("coverage").get<double>(), g.at("scannable_coverage").get<double>(),
                            g.at("accuracy_mean_m").get<double>(), g.at("accuracy_p95_m").get<double>(),
                            g.value("underside_points", 0), g.value("underside_coverage", 0.0),
                            g.value("accuracy_far_fraction", 0.0)},
          g.at("offset_m").get<double>(), g.at("offset_rad").get<double>()};
    }
    if (j.contains("scans_beneath_object")) in.scans_beneath = j["scans_beneath_object"].get<std::vector<int>>();
    const json processes = j.value("processes", json::array());
    for (const auto& p : processes) {
      in.processes.push_back({p.at("name").get<std::string>(), p.at("exit_code").get<int>(), p.at("clean").get<bool>(),
                              p.value("restarts", 0)});
    }
    const json outputs = j.value("outputs", json::object());  // named: items() must not outlive it
    for (const auto& [label, path] : outputs.items()) {
      in.outputs.emplace_back(label, path.get<std::string>());
    }
    if (j.contains("recording")) {
      const auto& r = j["recording"];
      RecordingSummary summary{r.at("file").get<std::string>(), r.at("bytes").get<std::uint64_t>(),
                               r.at("messages").get<std::uint64_t>(), r.at("channels").get<std::uint32_t>(),
                               r.at("complete").get<bool>(), r.value("problem", std::string()), {}};
      for (const auto& t : r.value("topics", json::array())) {
        summary.topics.emplace_back(t.at("topic").get<std::string>(), t.at("messages").get<std::uint64_t>());
      }
      in.recording = summary;
    }
  } catch (const json::exception& e) {
    return fail(ErrorCode::kInvalidArgument, std::string("run record: ") + e.what());
  }
  return in;
}

std::vector<int> axis_ticks(int n, int max_labels) {
  std::vector<int> ticks;
  if (n <= 0) return ticks;
  int step = 1;
  for (const int s : {1, 2, 5, 10, 20, 25, 50, 100, 200, 250, 500, 1000, 2000, 5000, 10000}) {
    step = s;
    if (n / s + 1 <= max_labels) break;
  }
  ticks.push_back(1);
  for (int t = step; t <= n; t += step) {
    if (t != 1) ticks.push_back(t);
  }
  return ticks;
}

std::string progress_line(const IterationRecord& r, int max_views) {
  const ShortReason why = short_reason(r.registered, r.phase == Phase::kExploration, r.moved, r.note, 120);
  std::string line = fmt::format("iteration {}/{} | {} | estimate {:.1f} % | {} targets | {}{}{}", r.iteration, max_views,
                                 to_string(r.phase), 100.0 * r.coverage_estimate, r.targets, why.status,
                                 why.line.empty() ? "" : ": ", why.line);
  // The heartbeat's detail holds 255 bytes: cut before, never inside a UTF-8 sequence.
  if (line.size() > 255) {
    std::size_t cut = 252;
    while (cut > 0 && (static_cast<unsigned char>(line[cut]) & 0xC0) == 0x80) --cut;
    line = line.substr(0, cut) + "...";
  }
  return line;
}

Expected<void> write_report(const ReportInput& in, const std::filesystem::path& folder, const ReportAssets& assets) {
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) return fail(ErrorCode::kIoError, fmt::format("cannot create {}: {}", folder.string(), ec.message()));
  std::ofstream(folder / "report.json") << report_json(in) << '\n';
  std::ofstream out(folder / "report.html");
  out << report_html(in, assets);
  if (!out) return fail(ErrorCode::kIoError, "cannot write " + (folder / "report.html").string());
  return {};
}

}  // namespace vantage::coordinator

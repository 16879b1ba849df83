#include "vantage/coordinator/report.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <numbers>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "base64.hpp"

namespace vantage::coordinator {
namespace {

using nlohmann::json;

std::string base64(const std::vector<std::uint8_t>& data) { return detail::base64(data); }

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

double stage_value(const IterationRecord& r, std::size_t stage) {
  switch (stage) {
    case 0: return r.scan_s;
    case 1: return r.registration_s;
    case 2: return r.nbv_s;
    case 3: return r.target_update_s;
    case 4: return r.map_update_s;
    case 5: return r.roadmap_update_s;
    case 6: return r.path_search_s;
    case 7: return r.iteration_s;
    default: return 0.0;
  }
}

// The plots are inline SVG drawn from the numbers (they read with JavaScript off), in a viewBox
// that scales with the page.
constexpr int kPlotW = 940, kLeft = 62, kRight = 62, kTop = 40, kBottom = 46;

double nice_ceiling(double v) {
  if (!(v > 0.0) || !std::isfinite(v)) return 1.0;
  const double e = std::pow(10.0, std::floor(std::log10(v)));
  for (const double m : {1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0}) {
    if (m * e >= v * (1.0 - 1e-9)) return m * e;
  }
  return 10.0 * e;
}

std::string number(double v) {
  std::string s = fmt::format("{:.3f}", v);
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  return s;
}

// Views 1..n along x, each its own slot (a bar, or a line's vertex at the slot's centre); 0..y_max up.
struct Frame {
  int n = 1;
  int h = 320;
  double y_max = 1.0;
  double plot_w() const { return kPlotW - kLeft - kRight; }
  double slot() const { return plot_w() / n; }
  double x(double view) const { return kLeft + (view - 0.5) * slot(); }
  double y(double v) const { return kTop + (1.0 - std::clamp(v / y_max, 0.0, 1.0)) * (h - kTop - kBottom); }
  double bottom() const { return h - kBottom; }
};

std::string svg_open(const Frame& f, const std::string& label) {
  return fmt::format("<svg class='plot' viewBox='0 0 {} {}' role='img' aria-label='{}' xmlns='http://www.w3.org/2000/svg' "
                     "font-family='sans-serif'>",
                     kPlotW, f.h, escape(label));
}

// Grid, y labels (`unit` after each), x labels at axis_ticks(n), the axis titles.
std::string axes(const Frame& f, const std::string& y_title, const std::string& unit) {
  std::string s;
  for (int k = 0; k <= 5; ++k) {
    const double v = f.y_max * k / 5.0;
    s += fmt::format("<line x1='{}' x2='{}' y1='{:.1f}' y2='{:.1f}' stroke='#e3e3e3'/>", kLeft, kPlotW - kRight, f.y(v),
                     f.y(v));
    s += fmt::format("<text x='{}' y='{:.1f}' font-size='12' text-anchor='end'>{}{}</text>", kLeft - 6, f.y(v) + 4,
                     number(v), unit);
  }
  for (const int t : axis_ticks(f.n)) {
    s += fmt::format("<line x1='{0:.1f}' x2='{0:.1f}' y1='{1:.1f}' y2='{2:.1f}' stroke='#888'/>", f.x(t), f.bottom(),
                     f.bottom() + 5);
    s += fmt::format("<text x='{:.1f}' y='{:.1f}' font-size='12' text-anchor='middle'>{}</text>", f.x(t), f.bottom() + 18,
                     t);
  }
  s += fmt::format("<line x1='{0}' x2='{1}' y1='{2:.1f}' y2='{2:.1f}' stroke='#888'/>", kLeft, kPlotW - kRight, f.bottom());
  s += fmt::format("<text x='{}' y='{}' font-size='13' text-anchor='middle'>view (iteration)</text>", kLeft + f.plot_w() / 2,
                   f.h - 6);
  s += fmt::format("<text transform='translate(14 {:.1f}) rotate(-90)' font-size='13' text-anchor='middle'>{}</text>",
                   (kTop + f.bottom()) / 2, escape(y_title));
  return s;
}

struct LegendItem {
  std::string colour;
  std::string label;
  bool box = false;  ///< a filled box (bars, bands) rather than a line
};

// One row above the plot; entries laid out by an estimate of their text's width.
std::string legend(const std::vector<LegendItem>& items) {
  std::string s;
  double x = kLeft;
  for (const auto& it : items) {
    if (it.box) {
      s += fmt::format("<rect x='{:.1f}' y='12' width='14' height='12' fill='{}'/>", x, it.colour);
    } else {
      s += fmt::format("<line x1='{0:.1f}' x2='{1:.1f}' y1='18' y2='18' stroke='{2}' stroke-width='3'/>", x, x + 14,
                       it.colour);
    }
    s += fmt::format("<text x='{:.1f}' y='22' font-size='12'>{}</text>", x + 19, escape(it.label));
    x += 19 + 6.6 * static_cast<double>(it.label.size()) + 16;
  }
  return s;
}

std::string polyline(const Frame& f, const std::vector<std::optional<double>>& values, const std::string& colour,
                     const std::string& extra = "") {
  std::string pts;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (values[i]) pts += fmt::format("{:.1f},{:.1f} ", f.x(static_cast<double>(i + 1)), f.y(*values[i]));
  }
  if (pts.empty()) return "";
  return fmt::format("<polyline fill='none' stroke='{}' stroke-width='2' {} points='{}'/>", colour, extra, pts);
}

// The scan of iteration k was taken at the view iteration k - 1 chose (the first one at the start).
bool scanned_from_exploration(const ReportInput& in, std::size_t i) {
  return i > 0 && in.run.iterations[i - 1].moved && in.run.iterations[i - 1].phase == Phase::kExploration;
}

// Coverage (estimate and ground truth) against views; scans from exploration views shaded.
std::string coverage_svg(const ReportInput& in) {
  const std::size_t n = in.run.iterations.size();
  if (n == 0) return "<p>No iterations.</p>";
  Frame f{static_cast<int>(n), 360, 100.0};
  std::string svg = svg_open(f, "coverage against views");
  for (std::size_t i = 0; i < n; ++i) {
    if (!scanned_from_exploration(in, i)) continue;
    svg += fmt::format("<rect x='{:.1f}' y='{}' width='{:.1f}' height='{:.1f}' fill='#ff7f0e' fill-opacity='0.18'>"
                       "<title>view {}: from an exploration view</title></rect>",
                       f.x(static_cast<double>(i + 1)) - f.slot() / 2, kTop, f.slot(), f.bottom() - kTop, i + 1);
  }
  svg += axes(f, "coverage", " %");
  std::vector<std::optional<double>> estimate, truth, scannable;
  for (std::size_t i = 0; i < n; ++i) {
    estimate.emplace_back(100.0 * in.run.iterations[i].coverage_estimate);
    const bool has = i < in.ground_truth.size() && in.ground_truth[i];
    truth.push_back(has ? std::optional(100.0 * in.ground_truth[i]->coverage) : std::nullopt);
    scannable.push_back(has ? std::optional(100.0 * in.ground_truth[i]->scannable_coverage) : std::nullopt);
  }
  std::vector<LegendItem> items{{"#1f77b4", "estimate (from the model)"}};
  svg += polyline(f, estimate, "#1f77b4");
  if (std::any_of(truth.begin(), truth.end(), [](const auto& v) { return v.has_value(); })) {
    svg += polyline(f, scannable, "#2ca02c");
    svg += polyline(f, truth, "#d62728", "stroke-dasharray='6 3'");
    items.push_back({"#2ca02c", "ground truth, scannable surface"});
    items.push_back({"#d62728", "ground truth, whole surface"});
  }
  if (in.run.exploration_views > 0) items.push_back({"#ff7f0e55", "scan from an exploration view", true});
  svg += legend(items);
  return svg + "</svg>";
}

struct StageSeries {
  const char* label;
  const char* colour;
  double IterationRecord::*value;
};

// Seconds per stage per iteration, stacked, with the iteration's wall time (stages overlap the arm's
// motion, so the stack may stand above it).
std::string stages_svg(const ReportInput& in) {
  const std::size_t n = in.run.iterations.size();
  if (n == 0) return "";
  static const StageSeries kSeries[] = {
      {"scan", "#7f7f7f", &IterationRecord::scan_s},
      {"registration", "#1f77b4", &IterationRecord::registration_s},
      {"NBV", "#ff7f0e", &IterationRecord::nbv_s},
      {"targets", "#bcbd22", &IterationRecord::target_update_s},
      {"map", "#2ca02c", &IterationRecord::map_update_s},
      {"roadmap", "#9467bd", &IterationRecord::roadmap_update_s},
      {"path search", "#8c564b", &IterationRecord::path_search_s},
      {"arm motion", "#c7c7c7", &IterationRecord::motion_s},
  };
  double top = 0.0;
  for (const auto& r : in.run.iterations) {
    double sum = 0.0;
    for (const auto& s : kSeries) sum += r.*s.value;
    top = std::max({top, sum, r.iteration_s});
  }
  Frame f{static_cast<int>(n), 340, nice_ceiling(top)};
  std::string svg = svg_open(f, "time per stage per iteration");
  svg += axes(f, "seconds", " s");
  const double bar = std::max(1.0, f.slot() * 0.8);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& r = in.run.iterations[i];
    double base = 0.0;
    for (const auto& s : kSeries) {
      const double v = r.*s.value;
      if (!(v > 0.0)) continue;
      svg += fmt::format("<rect x='{:.1f}' y='{:.1f}' width='{:.1f}' height='{:.2f}' fill='{}'><title>view {}: {} {:.3f} s"
                         "</title></rect>",
                         f.x(static_cast<double>(i + 1)) - bar / 2, f.y(base + v), bar, f.y(base) - f.y(base + v), s.colour,
                         i + 1, s.label, v);
      base += v;
    }
  }
  std::vector<std::optional<double>> wall;
  for (const auto& r : in.run.iterations) wall.emplace_back(r.iteration_s);
  svg += polyline(f, wall, "#000", "stroke-width='1.5'");
  std::vector<LegendItem> items;
  for (const auto& s : kSeries) items.push_back({s.colour, s.label, true});
  items.push_back({"#000", "whole iteration"});
  svg += legend(items);
  return svg + "</svg>";
}

// The sensor's travel: each motion's length (bars, by phase) and the total so far (line, right axis).
std::string travel_svg(const ReportInput& in) {
  const std::size_t n = in.run.iterations.size();
  if (n == 0) return "";
  double longest = 0.0, total = 0.0;
  std::vector<double> running;
  for (const auto& r : in.run.iterations) {
    longest = std::max(longest, r.cartesian_path_m);
    total += r.cartesian_path_m;
    running.push_back(total);
  }
  Frame f{static_cast<int>(n), 320, nice_ceiling(longest)};
  const double total_max = nice_ceiling(total);
  std::string svg = svg_open(f, "sensor travel");
  svg += axes(f, "sensor path of the motion, m", " m");
  for (int k = 0; k <= 5; ++k) {  // the right axis: the total
    svg += fmt::format("<text x='{}' y='{:.1f}' font-size='12' fill='#d62728'>{} m</text>", kPlotW - kRight + 6,
                       f.y(f.y_max * k / 5.0) + 4, number(total_max * k / 5.0));
  }
  svg += fmt::format("<text transform='translate({} {:.1f}) rotate(90)' font-size='13' text-anchor='middle' "
                     "fill='#d62728'>total, m</text>",
                     kPlotW - 10, (kTop + f.bottom()) / 2);
  const double bar = std::max(1.0, f.slot() * 0.8);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& r = in.run.iterations[i];
    if (!(r.cartesian_path_m > 0.0)) continue;
    const bool exploring = r.phase == Phase::kExploration;
    svg += fmt::format("<rect x='{:.1f}' y='{:.1f}' width='{:.1f}' height='{:.2f}' fill='{}'><title>after view {}: {:.3f} m "
                       "({})</title></rect>",
                       f.x(static_cast<double>(i + 1)) - bar / 2, f.y(r.cartesian_path_m), bar,
                       f.bottom() - f.y(r.cartesian_path_m), exploring ? "#ff7f0e" : "#1f77b4", i + 1, r.cartesian_path_m,
                       exploring ? "to an exploration view" : "to a modelling view");
  }
  std::vector<std::optional<double>> scaled;
  for (const double t : running) scaled.emplace_back(t / total_max * f.y_max);
  svg += polyline(f, scaled, "#d62728");
  svg += legend({{"#1f77b4", "to a modelling view", true},
                 {"#ff7f0e", "to an exploration view", true},
                 {"#d62728", fmt::format("total ({:.2f} m)", total)}});
  return svg + "</svg>";
}

}  // namespace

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
    if (i < in.ground_truth.size() && in.ground_truth[i]) {
      const auto& g = *in.ground_truth[i];
      it["ground_truth"] = {{"coverage", g.coverage},
                            {"scannable_coverage", g.scannable_coverage},
                            {"accuracy_mean_m", g.accuracy_mean_m},
                            {"accuracy_p95_m", g.accuracy_p95_m},
                            {"accuracy_far_fraction", g.accuracy_far_fraction},
                            {"underside_points", g.underside_points},
                            {"underside_coverage", g.underside_coverage}};
    }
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
  for (const auto& p : in.processes) processes.push_back({{"name", p.name}, {"exit_code", p.exit_code}, {"clean", p.clean}});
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
          Joints joints{};
          for (std::size_t k = 0; k < joints.size(); ++k) joints[k] = q6.at(k);
          r.trajectory.points.push_back(joints);
          r.trajectory.time_from_start_s.push_back(p.at("t_s").get<double>());
        }
      }
      if (it.contains("ground_truth")) {
        const auto& g = it["ground_truth"];
        in.ground_truth.resize(in.run.iterations.size() + 1);
        in.ground_truth.back() = GroundTruthSample{g.at("coverage").get<double>(), g.at("scannable_coverage").get<double>(),
                                                   g.at("accuracy_mean_m").get<double>(),
                                                   g.at("accuracy_p95_m").get<double>(), g.value("underside_points", 0),
                                                   g.value("underside_coverage", 0.0), g.value("accuracy_far_fraction", 0.0)};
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
      in.processes.push_back({p.at("name").get<std::string>(), p.at("exit_code").get<int>(), p.at("clean").get<bool>()});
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

namespace {

// Text inside <script>: "</script" would end the element early. In JSON and in JS strings and
// regular expressions "<\/script" means the same.
std::string script_safe(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    out += text[i];
    if (text[i] != '<' || i + 7 >= text.size()) continue;
    std::string next(text.substr(i + 1, 7));
    std::transform(next.begin(), next.end(), next.begin(), [](unsigned char c) { return std::tolower(c); });
    if (next == "/script") out += '\\';
  }
  return out;
}

// What the 3D view shows beside each iteration (the slider's caption).
std::string iterations_json(const ReportInput& in) {
  json a = json::array();
  for (std::size_t i = 0; i < in.run.iterations.size(); ++i) {
    const auto& r = in.run.iterations[i];
    const auto why = short_reason(r.registered, r.phase == Phase::kExploration, r.moved, r.note);
    json it = {{"iteration", r.iteration},
               {"view_from", i == 0 ? "start" : scanned_from_exploration(in, i) ? "exploration" : "modelling"},
               {"estimate", r.coverage_estimate},
               {"targets", r.targets},
               {"status", why.status},
               {"reason", why.line}};
    if (i < in.ground_truth.size() && in.ground_truth[i]) it["ground_truth"] = in.ground_truth[i]->scannable_coverage;
    a.push_back(it);
  }
  return a.dump();
}

}  // namespace

std::string report_html(const ReportInput& in, const ReportAssets& assets) {
  std::string html = "<!doctype html><html lang='en'><head><meta charset='utf-8'>"
                     "<meta name='viewport' content='width=device-width, initial-scale=1'><title>Vantage run " +
                     escape(in.run_id) + "</title><style>" + std::string(assets.css) + "</style></head><body>";
  html += fmt::format("<h1>Vantage: {} ({})</h1>", escape(in.scene), escape(in.method));
  {
    double scan_sum = 0.0;
    for (const auto& r : in.run.iterations) scan_sum += r.scan_s;
    html += fmt::format("<p>Sensor: {}; scan time per view {:.1f} s on average (column scan below).</p>", escape(in.sensor),
                        in.run.iterations.empty() ? 0.0 : scan_sum / static_cast<double>(in.run.iterations.size()));
  }
  html += fmt::format(
      "<p>Run <code>{}</code>: {} views ({} for exploration), ended because <b>{}</b>{}. Total {:.1f} s. "
      "Real collisions: <span class='{}'>{}</span>. Registration refusals: {}; scans never fused into the model: "
      "<span class='{}'>{}</span> (of the {} scans from modelling views, {} fused nothing).</p>",
      escape(in.run_id), in.run.iterations.size(), in.run.exploration_views, escape(in.run.termination),
      in.run.aborted ? " (aborted)" : "", in.run.total_s, in.run.collisions == 0 ? "" : "bad", in.run.collisions,
      in.run.registration_failures, in.run.scans_never_fused == 0 ? "" : "bad", in.run.scans_never_fused,
      in.run.modelling_scans, in.run.modelling_scans_unfused);
  if (in.run.model_stalled)
    html += "<p class='bad'>The model had stopped growing when the run ended: its last scans fused nothing, so the "
            "coverage estimate overstates what was modelled.</p>";
  const GroundTruthSample* last_gt = nullptr;
  for (const auto& g : in.ground_truth) {
    if (g) last_gt = &*g;
  }
  if (last_gt != nullptr) {
    html += fmt::format(
        "<p>Ground truth (simulation): coverage {:.1f} %, of the scannable surface {:.1f} %; accuracy mean "
        "{:.2f} mm, 95th percentile {:.2f} mm; {:.3f} % of the model's points more than 5 mm off.</p>",
        100 * last_gt->coverage, 100 * last_gt->scannable_coverage, 1000 * last_gt->accuracy_mean_m,
        1000 * last_gt->accuracy_p95_m, 100 * last_gt->accuracy_far_fraction);
    if (last_gt->underside_points > 0)
      html += fmt::format("<p>Surface facing down (seen only from below, e.g. a chair seat's underside): {:.1f} % of {} "
                          "scannable ground-truth points covered.</p>",
                          100 * last_gt->underside_coverage, last_gt->underside_points);
  }
  if (in.registered) {
    const auto& g = in.registered->quality;
    html += fmt::format(
        "<p>The final model registered to the object (it was {:.1f} mm and {:.2f}&deg; off as a whole: the first "
        "scan's measured pose anchors it): coverage {:.1f} %, of the scannable surface {:.1f} %{}; accuracy mean "
        "{:.2f} mm, 95th percentile {:.2f} mm.</p>",
        1000 * in.registered->offset_m, in.registered->offset_rad * 180.0 / std::numbers::pi, 100 * g.coverage,
        100 * g.scannable_coverage,
        g.underside_points > 0 ? fmt::format(", facing down {:.1f} %", 100 * g.underside_coverage) : std::string(),
        1000 * g.accuracy_mean_m, 1000 * g.accuracy_p95_m);
  }
  if (in.scans_beneath) {
    const auto& under = *in.scans_beneath;
    html += fmt::format("<p>Scans from beneath the object, looking up (the paper's Figure 4; the vertical line up from "
                        "the sensor meets the object): {}{}.</p>",
                        under.size(), under.empty() ? "" : fmt::format(" (iterations {})", fmt::join(under, ", ")));
  }

  if (in.view && !in.view->empty()) {
    html += "<h2>The run in 3D</h2>";
    if (assets.script.empty()) {
      html += "<p class='bad'>This vantage_report was built without the 3D view (three.js was not installed: "
              "deploy/install_deps.sh installs it).</p>";
    } else {
      html += "<div id='view3d' class='view3d'><noscript>The 3D view needs JavaScript.</noscript></div>"
              "<p class='caption'>Drag to turn, scroll to zoom, right-drag to pan. The slider picks a view: the arm "
              "where it took that scan, the model as it stood after it, the path so far. Unknown space and missed "
              "ground truth are of the run's end.</p>";
      html += "<script type='application/json' id='vantage-view'>" + script_safe(view3d_json(*in.view)) + "</script>";
      html += "<script type='application/json' id='vantage-iterations'>" + script_safe(iterations_json(in)) + "</script>";
    }
  }

  html += "<section id='plots'><h2>Coverage against views</h2>" + coverage_svg(in);
  html += "<h2>Time per stage</h2>" + stages_svg(in) +
          "<p class='caption'>Seconds per iteration, stacked by stage; the line is the iteration's wall time (the "
          "stages overlap the arm's motion, and the services run side by side, so the stack may stand above it).</p>";
  html += "<h2>Sensor travel</h2>" + travel_svg(in) + "</section>";

  html += "<h2>Table I: time per iteration</h2><table class='table-i'><tr><th>stage</th><th>this run, mean s</th>"
          "<th>paper s</th><th>speed-up</th></tr>";
  const auto means = stage_means(in.run);
  for (std::size_t s = 0; s < means.size(); ++s) {
    const double paper = paper_table()[s].paper_s;
    html += fmt::format("<tr><td>{}</td><td>{:.4f}</td><td>{:.0f}</td><td>{}</td></tr>", paper_table()[s].name,
                        means[s], paper, means[s] > 0 ? fmt::format("{:.0f}x", paper / means[s]) : "-");
  }
  html += "</table><p>Complete iteration includes arm motion. Planning compute (everything but the scan and "
          "arm motion) per iteration is in the column planning below.</p>";

  html += "<section id='iterations'><h2>Iterations</h2><p class='caption'>Times in seconds. <i>phase</i>: how the view after this scan was "
          "chosen. <i>status</i>: what became of the scan, then of the motion after it. Click a reason for the "
          "whole of it.</p><div class='scroll'><table class='iterations'><tr><th>#</th><th>phase</th><th>status</th>"
          "<th>targets</th><th>estimate</th><th>GT cov.</th><th>scan</th><th>reg.</th><th>NBV</th><th>targets</th>"
          "<th>map</th><th>roadmap</th><th>path</th><th>motion</th><th>sensor m</th><th>planning</th>"
          "<th class='reason'>reason</th></tr>";
  for (std::size_t i = 0; i < in.run.iterations.size(); ++i) {
    const auto& r = in.run.iterations[i];
    const std::string gt = i < in.ground_truth.size() && in.ground_truth[i]
                               ? fmt::format("{:.1f} %", 100 * in.ground_truth[i]->coverage)
                               : "-";
    const ShortReason why = short_reason(r.registered, r.phase == Phase::kExploration, r.moved, r.note, 84);
    std::string status = escape(why.status);  // the scan's fate over the motion's: a narrow column
    if (const auto comma = status.find(", "); comma != std::string::npos) status.replace(comma, 2, "<br>");
    std::string reason;
    if (!r.note.empty()) {
      reason = why.line == r.note ? escape(r.note)
                                  : fmt::format("<details><summary>{}</summary><div class='full'>{}</div></details>",
                                                escape(why.line), escape(r.note));
    }
    html += fmt::format(
        "<tr class='{}'><td>{}</td><td>{}</td><td class='status{}'>{}</td><td>{}</td><td>{:.1f} %</td><td>{}</td>"
        "<td>{:.3f}</td><td>{:.3f}</td><td>{:.3f}</td><td>{:.3f}</td><td>{:.3f}</td><td>{:.3f}</td><td>{:.3f}</td>"
        "<td>{:.2f}</td><td>{:.2f}</td><td>{:.3f}</td><td class='reason'>{}</td></tr>",
        r.phase == Phase::kExploration ? "exploration" : "modelling", r.iteration, to_string(r.phase),
        r.registered ? "" : " bad", status, r.targets, 100 * r.coverage_estimate, gt, r.scan_s,
        r.registration_s, r.nbv_s, r.target_update_s, r.map_update_s, r.roadmap_update_s, r.path_search_s, r.motion_s,
        r.cartesian_path_m, r.planning_compute_s(), reason);
  }
  html += "</table></div></section>";

  if (!in.pictures.empty()) {
    html += "<h2>The model</h2><div>";
    for (const auto& [caption, image] : in.pictures) {
      html += fmt::format("<figure><img src='data:image/png;base64,{}' alt='{}' width='{}' height='{}'>"
                          "<figcaption>{}</figcaption></figure>",
                          base64(encode_png(image)), escape(caption), image.width, image.height, escape(caption));
    }
    html += "</div>";
  }
  if (!in.processes.empty()) {
    html += "<h2>Processes</h2><table><tr><th>process</th><th>exit code</th><th>clean</th></tr>";
    for (const auto& p : in.processes) {
      html += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td></tr>", escape(p.name), p.exit_code,
                          p.clean ? "yes" : "<span class='bad'>no</span>");
    }
    html += "</table>";
  }
  if (in.recording) {
    const auto& r = *in.recording;
    html += fmt::format("<h2>Recording</h2><p><a href='{}'>{}</a>: {:.1f} MB, {} messages on {} channels{}{}. "
                        "Every topic's traffic as it arrived (CDR payloads, OMG IDL schemas), e.g. for Foxglove.</p>",
                        escape(r.file), escape(r.file), static_cast<double>(r.bytes) / 1e6, r.messages, r.channels,
                        r.complete ? "" : " <span class='bad'>(cut short: counted by recovery)</span>",
                        r.problem.empty() ? "" : " <span class='bad'>" + escape(r.problem) + "</span>");
    if (!r.topics.empty()) {
      html += "<table><tr><th>topic</th><th>messages</th></tr>";
      for (const auto& [topic, n] : r.topics) html += fmt::format("<tr><td>{}</td><td>{}</td></tr>", escape(topic), n);
      html += "</table>";
    }
  }
  if (!in.outputs.empty()) {
    html += "<h2>Outputs</h2><ul>";
    for (const auto& [label, path] : in.outputs) {
      html += fmt::format("<li>{}: <a href='{}'>{}</a></li>", escape(label), escape(path), escape(path));
    }
    html += "</ul>";
  }
  // Last, so the page's text and plots show before the 3D view's script runs.
  if (in.view && !in.view->empty() && !assets.script.empty()) html += "<script>" + script_safe(assets.script) + "</script>";
  html += "</body></html>\n";
  return html;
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

// The run report as one HTML file that opens offline.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <numbers>
#include <nlohmann/json.hpp>

#include "report_detail.hpp"

namespace vantage::coordinator {

using nlohmann::json;
using report_detail::base64;
using report_detail::escape;
using report_detail::coverage_svg;
using report_detail::scanned_from_exploration;
using report_detail::stages_svg;
using report_detail::travel_svg;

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

namespace {

// The run in a few lines: how it ended, collisions, fusion, the ground truth.
std::string summary_html(const ReportInput& in) {
  std::string html;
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

  return html;
}

// The 3D view's element and data (its script comes last).
std::string view_html(const ReportInput& in, const ReportAssets& assets) {
  std::string html;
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

  return html;
}

// One row per iteration: stages, status and reason.
std::string iterations_html(const ReportInput& in) {
  std::string html;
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
  return html;
}

// Pictures of the model, processes, the recording, the outputs.
std::string appendix_html(const ReportInput& in) {
  std::string html;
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
    html += "<h2>Processes</h2><table><tr><th>process</th><th>exit code</th><th>clean</th><th>restarts</th></tr>";
    for (const auto& p : in.processes) {
      html += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>", escape(p.name), p.exit_code,
                          p.clean ? "yes" : "<span class='bad'>no</span>", p.restarts);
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
  return html;
}

}  // namespace

std::string report_html(const ReportInput& in, const ReportAssets& assets) {
  std::string html = "<!doctype html><html lang='en'><head><meta charset='utf-8'>"
                     "<meta name='viewport' content='width=device-width, initial-scale=1'><title>Vantage run " +
                     escape(in.run_id) + "</title><style>" + std::string(assets.css) + "</style></head><body>";
  html += summary_html(in);
  html += view_html(in, assets);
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

  html += iterations_html(in);
  html += appendix_html(in);
  // Last, so the page's text and plots show before the 3D view's script runs.
  if (in.view && !in.view->empty() && !assets.script.empty()) html += "<script>" + script_safe(assets.script) + "</script>";
  html += "</body></html>\n";
  return html;
}

}  // namespace vantage::coordinator

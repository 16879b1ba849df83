// vantage_scan_client: asks the running sensor for one scan over DDS and saves it (a check that
// the sensor answers for the pose the arm reached, and a tool to grab scans from a live run).
//   vantage_scan_client --scene bunny --domain D --write-scan out/scan1 [--sequence 1] [--timeout 20]
#include <CLI/CLI.hpp>

#include <cstdio>

#include "vantage/core/process.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/robot/robot.hpp"
#include "vantage/scene/scene.hpp"
#include "vantage/sensor_sim/scan_io.hpp"

using namespace vantage;
using namespace std::chrono_literals;

namespace {

int run_tool(int argc, char** argv) {
  CLI::App app{"Request one range image from the sensor over DDS and save it"};
  std::string scene_arg, prefix, run_id = "scan-client";
  int domain = -1;
  std::uint64_t sequence = 1;
  double timeout_s = 20.0;
  app.add_option("--scene", scene_arg, "scene file or name (for the arm's forward kinematics)")->required();
  app.add_option("--domain", domain, "DDS domain id");
  app.add_option("--write-scan", prefix, "output prefix")->required();
  app.add_option("--sequence", sequence, "scan sequence to request")->check(CLI::PositiveNumber);
  app.add_option("--run-id", run_id, "run id for the request");
  app.add_option("--timeout", timeout_s, "seconds to wait")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  const auto setup = scene::load_scene_setup(scene::resolve_scene_path(scene_arg));
  const auto arm = robot::make_arm(setup.robot, setup.file);
  dds::Participant participant(dds::ParticipantOptions().with_name("scan_client").with_domain(domain));
  auto requests = participant.writer(dds::topics::kScanRequest);
  auto images = participant.reader(dds::topics::kRangeImage);
  auto joints = participant.reader(dds::topics::kJointState);
  const auto wait = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(timeout_s));
  if (!requests.wait_for_matched(1, wait) || !images.wait_for_matched(1, wait)) {
    std::fprintf(stderr, "vantage_scan_client: no sensor on domain %d\n", participant.domain_id());
    return 3;
  }
  auto state = joints.wait_take(wait);  // the arm's latest reported state (durable topic)
  msg::ScanRequest request;
  request.header(dds::make_header(run_id, sequence, "world"));
  request.request_id(sequence);
  if (auto ok = requests.write(request); !ok) {
    std::fprintf(stderr, "vantage_scan_client: %s\n", ok.error().message.c_str());
    return 1;
  }
  auto reply = images.wait_take(wait);
  if (!reply) {
    std::fprintf(stderr, "vantage_scan_client: no range image within %.1f s\n", timeout_s);
    return 4;
  }
  auto image = dds::to_range_image(*reply);
  if (!image) {
    std::fprintf(stderr, "vantage_scan_client: %s\n", image.error().message.c_str());
    return 1;
  }
  if (auto ok = sensor_sim::write_scan(prefix, *image); !ok) {
    std::fprintf(stderr, "vantage_scan_client: %s\n", ok.error().message.c_str());
    return 1;
  }
  const kinematics::Joints& q = image->joints_rad;
  const double fk_error = (arm.forward(q).matrix() - image->T_world_sensor.matrix()).cwiseAbs().maxCoeff();
  int finite = 0;
  for (float r : image->ranges_m) finite += std::isfinite(r);
  std::printf("scan %llu (request %llu): %d finite ranges -> %s.{json,ranges.f32,ply}\n",
              static_cast<unsigned long long>(reply->header().scan_sequence()),
              static_cast<unsigned long long>(reply->request_id()), finite, prefix.c_str());
  std::printf("stamped joints [%.4f %.4f %.4f %.4f %.4f %.4f], |FK(joints) - T_world_sensor| = %.2e\n", q[0], q[1],
              q[2], q[3], q[4], q[5], fk_error);
  if (state) {
    auto js = dds::from_msg(*state);
    if (js) std::printf("arm's reported joints at request: max |difference| = %.2e rad\n",
                        (js->positions_rad - q).cwiseAbs().maxCoeff());
  }
  return 0;
}

}  // namespace

// The one catch ladder (docs/contracts.md, "Exit codes"): nothing this process throws ends in std::terminate.
int main(int argc, char** argv) {
  return vantage::run_main("scan_client", [&] { return run_tool(argc, argv); });
}

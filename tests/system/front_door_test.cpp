// vantage_launch as the front door: what a user mistypes (a scene, a flag, an output folder) is
// refused before any process starts, with the real message on the terminal and exit code 2, and
// nothing written; a service that fails anyway is named with the end of its log; the services die
// with their launcher; another run on the domain stops the run. vantage_report refuses another
// scene's ground truth. Every case runs the real executables on scenes written to a temp folder.

#include <gtest/gtest.h>
#include <linux/capability.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <numbers>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/read_file.hpp"
#include "support/wait.hpp"
#include "vantage/coordinator/report.hpp"
#include "vantage/dds/domain.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/dds/status_publisher.hpp"
#include "vantage/kinematics/collision_model.hpp"
#include "vantage/robot/robot.hpp"
#include "vantage/scene/scene.hpp"

namespace fs = std::filesystem;
using vantage::test::read_text;
using namespace vantage;
using Clock = std::chrono::steady_clock;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const fs::path kBin = VANTAGE_BIN_DIR;
const fs::path kSource = VANTAGE_SOURCE_DIR;

void write_text(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}

// A folder of its own per test.
fs::path case_dir(const std::string& name) {
  const fs::path dir = fs::path(VANTAGE_TEST_TMP) / "front_door" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

struct Result {
  int code = -1;
  std::string out, err;
};

// Whom a permission case runs as. Root may write anywhere: as root the program runs without the
// capabilities that override file modes (dropped from the bounding set, so execve does not give
// them back), and a folder of mode 0500 refuses it as it refuses any user.
enum class As { kSelf, kUnprivileged };

pid_t start(const std::vector<std::string>& args, const fs::path& out_file, const fs::path& err_file, As as = As::kSelf) {
  std::vector<char*> argv;
  std::vector<std::string> copy = args;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    std::freopen(out_file.c_str(), "w", stdout);
    std::freopen(err_file.c_str(), "w", stderr);
    if (as == As::kUnprivileged && ::geteuid() == 0 &&
        (prctl(PR_CAPBSET_DROP, CAP_DAC_OVERRIDE, 0, 0, 0) != 0 || prctl(PR_CAPBSET_DROP, CAP_DAC_READ_SEARCH, 0, 0, 0) != 0)) {
      std::perror("prctl(PR_CAPBSET_DROP)");
      _exit(126);
    }
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

std::optional<int> wait_exit(pid_t pid, std::chrono::seconds limit) {
  int status = 0;
  if (vantage::test::wait_until([&] { return waitpid(pid, &status, WNOHANG) == pid; }, limit, std::chrono::milliseconds(20))) {
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  return std::nullopt;
}

// Runs a program to its end (bounded), with its stdout and stderr.
Result run(const std::vector<std::string>& args, const fs::path& dir, As as = As::kSelf) {
  const pid_t pid = start(args, dir / "stdout.txt", dir / "stderr.txt", as);
  const auto code = wait_exit(pid, std::chrono::seconds(120));
  Result r;
  r.code = code.value_or(-1);
  r.out = read_text(dir / "stdout.txt");
  r.err = read_text(dir / "stderr.txt");
  return r;
}

// vantage_launch with `args` and --out <dir>/run (unless args give --out).
Result launch(const fs::path& dir, std::vector<std::string> args, As as = As::kSelf) {
  args.insert(args.begin(), (kBin / "vantage_launch").string());
  if (std::find(args.begin(), args.end(), "--out") == args.end()) args.insert(args.end(), {"--out", (dir / "run").string()});
  return run(args, dir, as);
}

bool alive(pid_t pid) { return kill(pid, 0) == 0; }

// The chair scene (primitives only: no mesh to read), with `from` replaced by `to` in its text.
std::string chair(const std::string& from = "", const std::string& to = "") {
  std::string text = read_text(kSource / "config/scenes/chair.yaml");
  if (!from.empty()) {
    const auto pos = text.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    if (pos != std::string::npos) text.replace(pos, from.size(), to);
  }
  return text;
}

// Asserts the launcher refused `scene_text` with exit 2, every needle on stderr, and started
// nothing: the run folder (which would hold logs/) was never created.
void expect_refused(const std::string& name, const std::string& scene_text, const std::vector<std::string>& needles) {
  const fs::path dir = case_dir(name);
  write_text(dir / "scene.yaml", scene_text);
  const Result r = launch(dir, {"--scene", (dir / "scene.yaml").string()});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("vantage_launch: "), std::string::npos) << r.err;
  for (const auto& n : needles) EXPECT_NE(r.err.find(n), std::string::npos) << "'" << n << "' not in: " << r.err;
  EXPECT_FALSE(fs::exists(dir / "run")) << "the launcher wrote its run folder";
  // One line: the message, nothing else on the terminal.
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.out, "") << r.out;
}

// ---- the scene ---------------------------------------------------------------------------------

TEST(FrontDoor, BadYaml) {
  expect_refused("bad_yaml", chair("name: chair", "name: [chair"), {"scene.yaml", "not valid YAML"});
}

// The chair scene with its object replaced by the mesh `file`.
std::string chair_with_mesh(const std::string& file) {
  std::string text = chair();
  const auto from = text.find("\nobject:");
  const auto to = text.find("\nsupports:");
  return text.replace(from, to - from, fmt::format("\nobject:\n  name: thing\n  mesh: {}\n  pose: {{xyz: [1.45, 0.0, 0.3]}}\n", file));
}

TEST(FrontDoor, MissingMesh) {
  expect_refused("missing_mesh", chair_with_mesh("meshes/none.ply"), {"scene.yaml", "object.mesh", "mesh file not found", "none.ply"});
}

TEST(FrontDoor, GarbageMesh) {
  for (const std::string ext : {"ply", "stl", "obj"}) {
    const fs::path dir = case_dir("garbage_mesh_" + ext);
    write_text(dir / ("garbage." + ext), "this is not a mesh \x01\x02\x03\n");
    write_text(dir / "scene.yaml", chair_with_mesh("garbage." + ext));
    const Result r = launch(dir, {"--scene", (dir / "scene.yaml").string()});
    EXPECT_EQ(r.code, 2) << ext << ": " << r.err;
    EXPECT_NE(r.err.find("scene.yaml: object.mesh: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("garbage." + ext), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "run"));
  }
}

TEST(FrontDoor, MissingKey) {
  const std::string text = chair();
  const auto from = text.find("roi:");
  const auto to = text.find("object:");
  expect_refused("missing_key", std::string(text).replace(from, to - from, ""), {"scene.yaml", "roi", "missing required key"});
}

TEST(FrontDoor, TypoKey) {
  expect_refused("typo_key", chair("  builtin: large_6r", "  bultin: large_6r"), {"scene.yaml", "robot.bultin", "unknown key"});
}

TEST(FrontDoor, NanInAPose) {
  expect_refused("nan_pose", chair("pose: {xyz: [1.45, 0.42, 0.45]}", "pose: {xyz: [.nan, 0.42, 0.45]}"),
                 {"scene.yaml", "obstacles[0].pose.xyz", "finite"});
}

TEST(FrontDoor, ObjectOutsideTheWorkspace) {
  expect_refused("outside", chair("pose: {xyz: [1.45, 0.0, 0.0], rpy_deg: [0, 0, 0]}", "pose: {xyz: [1.45, 0.0, 3.0], rpy_deg: [0, 0, 0]}"),
                 {"scene.yaml", "object", "outside the workspace"});
}

TEST(FrontDoor, MissingUrdf) {
  expect_refused("missing_urdf", chair("  builtin: large_6r", "  urdf: robots/none.urdf"),
                 {"scene.yaml", "robot.urdf", "URDF file not found", "none.urdf"});
}

TEST(FrontDoor, FolderAsScene) {
  const fs::path dir = case_dir("folder_scene");
  fs::create_directories(dir / "scenes.yaml");
  const Result r = launch(dir, {"--scene", (dir / "scenes.yaml").string()});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("is a folder, not a scene file"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "run"));
  // The services refuse it alike (they crashed on it with an uncaught std::ios_base::failure).
  for (const char* service : {"vantage_arm_sim", "vantage_sensor_sim", "vantage_mapping", "vantage_registration",
                              "vantage_nbv", "vantage_motion", "vantage_coordinator"}) {
    const Result s = run({(kBin / service).string(), "--scene", (dir / "scenes.yaml").string(), "--out",
                          (dir / "service_out").string()},
                         dir);
    EXPECT_EQ(s.code, 2) << service << ": " << s.err;
    EXPECT_NE((s.err + s.out).find("is a folder, not a file"), std::string::npos) << service << ": " << s.err << s.out;
  }
}

TEST(FrontDoor, UnknownSceneNameListsTheScenes) {
  const fs::path dir = case_dir("unknown_scene");
  const Result r = launch(dir, {"--scene", "bunyn"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--scene bunyn: no such scene"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bunny, chair"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "run"));
}

// ---- the arm's start ---------------------------------------------------------------------------

struct ChairArm {
  scene::Scene scene = scene::load_scene(kSource / "config/scenes/chair.yaml");
  kinematics::ArmModel arm = robot::make_arm(scene.setup.robot, scene.setup.file);
  kinematics::Joints q0 = robot::initial_joints(scene.setup.robot);
};

std::string joints_line(const kinematics::Joints& q) {
  return fmt::format("  initial_joints_deg: [{:.9f}, {:.9f}, {:.9f}, {:.9f}, {:.9f}, {:.9f}]", q[0] / kDeg, q[1] / kDeg,
                     q[2] / kDeg, q[3] / kDeg, q[4] / kDeg, q[5] / kDeg);
}
const std::string kChairJoints = "  initial_joints_deg: [-4.2, -4.6, 127.2, -8.1, -68.2, -81.6]";

TEST(FrontDoor, JointOutsideItsLimits) {
  const ChairArm c;
  kinematics::Joints q = c.q0;
  const auto& L = c.arm.limits();
  q[2] = L.upper_rad[2] + 10 * kDeg;
  expect_refused("joint_limits", chair(kChairJoints, joints_line(q)),
                 {"scene.yaml: robot.initial_joints_deg: joint 3 (" + c.arm.joint_names()[2] + ")",
                  fmt::format("at {:.2f} deg is outside its limits [{:.2f}, {:.2f}] deg", q[2] / kDeg, L.lower_rad[2] / kDeg,
                              L.upper_rad[2] / kDeg)});
}

// A box of side `side_m` round the middle of the forearm (frames 3 to 4) at the chair's start.
std::string box_on_forearm(const ChairArm& c, double side_m) {
  std::vector<geometry::Pose> T;
  c.arm.link_poses(c.q0, T);
  const Eigen::Vector3d m = 0.5 * (T[3].translation() + T[4].translation());
  return fmt::format("{{shape: box, size_m: [{2}, {2}, {2}], pose: {{xyz: [{0:.4f}, {1:.4f}, {3:.4f}]}}}}", m.x(), m.y(),
                     side_m, m.z());
}

TEST(FrontDoor, StartTouchingAnObstacle) {
  const ChairArm c;
  expect_refused("start_obstacle", chair("obstacles:\n", "obstacles:\n  - {name: wall, " + box_on_forearm(c, 0.3).substr(1) + "\n"),
                 {"scene.yaml: robot.initial_joints_deg: the arm starts in collision", "touches obstacle 'wall'"});
}

TEST(FrontDoor, StartTouchingASupport) {
  const ChairArm c;
  expect_refused("start_support", chair("supports:\n", "supports:\n  - {name: shelf, " + box_on_forearm(c, 0.3).substr(1) + "\n"),
                 {"the arm starts in collision", "touches support 'shelf'"});
}

TEST(FrontDoor, StartInsideAnObstacle) {
  // A 1.2 m box round the forearm: some links cross its faces, the forearm lies wholly inside it,
  // which only the enclosure test sees.
  const ChairArm c;
  expect_refused("start_inside", chair("obstacles:\n", "obstacles:\n  - {name: vault, " + box_on_forearm(c, 1.2).substr(1) + "\n"),
                 {"the arm starts in collision", "is inside obstacle 'vault'"});
}

TEST(FrontDoor, StartTouchingTheObject) {
  // The forearm inside the object: the chair's seat moved onto it (the ROI follows).
  const ChairArm c;
  std::vector<geometry::Pose> T;
  c.arm.link_poses(c.q0, T);
  const Eigen::Vector3d m = 0.5 * (T[3].translation() + T[4].translation());
  std::string text = chair("pose: {xyz: [1.45, 0.0, 0.0], rpy_deg: [0, 0, 0]}",
                           fmt::format("pose: {{xyz: [{:.4f}, {:.4f}, {:.4f}], rpy_deg: [0, 0, 0]}}", m.x(), m.y(), m.z() - 0.43));
  text.replace(text.find("center_m: [1.45, 0.0, 0.458]"), 28, fmt::format("center_m: [{:.4f}, {:.4f}, {:.4f}]", m.x(), m.y(), m.z()));
  expect_refused("start_object", text, {"the arm starts in collision", "touches the object 'chair'"});
}

TEST(FrontDoor, StartInSelfCollision) {
  // A configuration within the limits, clear of the chair scene's bodies, with links touching each
  // other: the first on a grid of the shoulder, the elbow and the wrist.
  const ChairArm c;
  const kinematics::RobotCollisionModel self(c.arm);
  const auto world = robot::make_world_collision(c.arm, c.scene.world);
  const auto& L = c.arm.limits();
  const auto at = [&](int j, double f) { return L.lower_rad[j] + f * (L.upper_rad[j] - L.lower_rad[j]); };
  std::optional<kinematics::Joints> folded;
  for (double s1 = 0.0; s1 <= 1.0 && !folded; s1 += 0.1) {
    for (double e = 0.01; e <= 0.99 && !folded; e += 0.049) {
      for (double w = 0.01; w <= 0.99 && !folded; w += 0.049) {
        kinematics::Joints q = c.q0;
        q[1] = at(1, s1);
        q[2] = at(2, e);
        q[4] = at(4, w);
        const auto contacts = world.contacts(q);
        if (!self.self_collision_pairs(q).empty() && world.enclosed(q).empty() &&
            std::all_of(contacts.begin(), contacts.end(), [](const auto& x) { return x.obstacle < 0; })) {
          folded = q;
        }
      }
    }
  }
  ASSERT_TRUE(folded) << "no self-colliding configuration on the grid";
  const auto pair = self.self_collision_pairs(*folded).front();
  const auto& names = c.arm.frame_names();
  expect_refused("start_self", chair(kChairJoints, joints_line(*folded)),
                 {"the arm starts in collision",
                  fmt::format("link {} touches link {} (self collision)", names[static_cast<std::size_t>(pair.a)],
                              names[static_cast<std::size_t>(pair.b)])});
}

TEST(FrontDoor, TheDefaultScenesPassTheStartCheck) {
  for (const char* name : {"bunny", "chair", "teapot", "dragon", "armadillo"}) {
    const auto scene = scene::load_scene(scene::resolve_scene_path(name));
    const auto arm = robot::make_arm(scene.setup.robot, scene.setup.file);
    EXPECT_NO_THROW(robot::check_scene_start(scene, arm)) << name;
  }
}

// ---- the flags ---------------------------------------------------------------------------------

TEST(FrontDoor, BadFlags) {
  const fs::path dir = case_dir("flags");
  const auto refused = [&](std::vector<std::string> args, const std::string& needle) {
    const Result r = launch(dir, std::move(args));
    EXPECT_EQ(r.code, 2) << needle << ": " << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << "'" << needle << "' not in: " << r.err;
    EXPECT_FALSE(fs::exists(dir / "run"));
  };
  refused({"--max-views", "-1"}, "--max-views");
  refused({"--domain", "999"}, "DDS domain 999 is outside 0..232");
  refused({"--domain", "x"}, "--domain");
  refused({"--method", "best"}, "--method");
  refused({"--method", "target_cones"}, "unknown view method 'target_cones' (accepted: paper, volumetric, random)");
  refused({"--only", "mappin"}, "--only");
  refused({"--sene", "bunny"}, "--sene");
  refused({"--compute-budget", "-1"}, "--compute-budget");
  refused({"--run-id", "../elsewhere"}, "--run-id");
  refused({"--seed", "-1"}, "--seed");
  const Result help = launch(dir, {"--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("--resume"), std::string::npos);
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) text.replace(at, from.size(), to);
  return text;
}

// --host-plan: a plan (config/hosts/two-hosts.yaml, whose addresses are the multi-host test's, on
// no interface of this machine) is refused on a host it does not describe, and without what every
// host must share; --print-env writes the host's settings without starting anything.
TEST(FrontDoor, HostPlan) {
  const fs::path dir = case_dir("host_plan");
  const std::string plan = (kSource / "config/hosts/two-hosts.yaml").string();
  const auto refused = [&](std::vector<std::string> args, const std::string& needle) {
    const Result r = launch(dir, std::move(args));
    EXPECT_EQ(r.code, 2) << needle << ": " << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << "'" << needle << "' not in: " << r.err;
    EXPECT_FALSE(fs::exists(dir / "run"));
  };
  refused({"--host-plan", plan}, "--host-plan: give this host's name in it too (--host NAME)");
  refused({"--host", "robot"}, "--host: give the host plan it names");
  refused({"--host-plan", plan, "--host", "gpu", "--run-id", "r1"}, "--host gpu: no such host in");
  refused({"--host-plan", plan, "--host", "robot", "--run-id", "r1", "--domain", "40"}, "--domain: the host plan gives");
  refused({"--host-plan", plan, "--host", "robot", "--run-id", "r1", "--skip", "nbv"}, "--only/--skip");
  refused({"--host-plan", plan, "--host", "robot", "--run-id", "r1"},
          "--host robot: its address 10.231.0.1");
  refused({"--host-plan", "no-such-plan", "--host", "robot", "--run-id", "r1"}, "--host-plan no-such-plan: no such file");
  // A plan whose robot is this machine (loopback): it goes as far as the run id.
  write_text(dir / "local.yaml", replaced(read_text(plan), "10.231.0.1", "127.0.0.1"));
  refused({"--host-plan", (dir / "local.yaml").string(), "--host", "robot"},
          "--run-id: give the run id, the same on every host");
  const Result env = launch(dir, {"--host-plan", plan, "--host", "compute", "--print-env"});
  EXPECT_EQ(env.code, 0) << env.err;
  EXPECT_NE(env.out.find("VANTAGE_SERVICES=\"mapping motion\""), std::string::npos) << env.out;
  EXPECT_NE(env.out.find("ROS_DISCOVERY_SERVER=10.231.0.1:11811"), std::string::npos) << env.out;
  EXPECT_NE(env.out.find("VANTAGE_DDS_PARTICIPANT=vantage.udp"), std::string::npos) << env.out;
  EXPECT_EQ(env.out.find("VANTAGE_DISCOVERY_ADDRESS"), std::string::npos) << "compute runs no discovery server";
  EXPECT_FALSE(fs::exists(dir / "run"));
}

TEST(FrontDoor, DomainHeldByAnotherRun) {
  const fs::path dir = case_dir("domain_held");
  // A sibling process holds a domain's lock, as another vantage_launch would: the first free one from 232 down.
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t holder = fork();
  if (holder == 0) {
    int got = -1;
    for (int id = 232; id >= 150 && got < 0; --id)
      if (vantage::dds::reserve_exact_domain_id(id) == 0) got = id;
    (void)!write(ready[1], &got, sizeof got);
    pause();
    _exit(0);
  }
  int id = -1;
  ASSERT_EQ(read(ready[0], &id, sizeof id), static_cast<ssize_t>(sizeof id));
  ASSERT_GE(id, 0) << "no free domain to hold";
  const Result r = launch(dir, {"--scene", "chair", "--domain", std::to_string(id)});
  kill(holder, SIGKILL);
  waitpid(holder, nullptr, 0);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find(fmt::format("--domain {}: in use on this host by process {}", id, holder)), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "run"));
}

TEST(FrontDoor, MissingDdsProfiles) {
  const fs::path dir = case_dir("dds_profiles");
  ::setenv("VANTAGE_DDS_PROFILES", (dir / "none.xml").c_str(), 1);
  const Result r = launch(dir, {"--scene", "chair"});
  ::unsetenv("VANTAGE_DDS_PROFILES");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("none.xml"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "run"));
}

// ---- the output folder -------------------------------------------------------------------------

TEST(FrontDoor, OutIsAFileOrCannotBeCreated) {
  const fs::path dir = case_dir("out_file");
  write_text(dir / "file", "keep me\n");
  Result r = launch(dir, {"--scene", "chair", "--out", (dir / "file").string()});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("is a file, not a folder"), std::string::npos) << r.err;
  r = launch(dir, {"--scene", "chair", "--out", (dir / "file" / "run").string()});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("cannot be created: " + (dir / "file").string() + " is a file, not a folder"), std::string::npos) << r.err;
  EXPECT_EQ(read_text(dir / "file"), "keep me\n");
  fs::create_directories(dir / "locked");
  fs::permissions(dir / "locked", fs::perms::owner_read | fs::perms::owner_exec);
  r = launch(dir, {"--scene", "chair", "--out", (dir / "locked" / "run").string()}, As::kUnprivileged);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("Permission denied"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "locked" / "run"));
  fs::permissions(dir / "locked", fs::perms::owner_all);
}

// An earlier run's folder: its files, each with a known text.
fs::path earlier_run(const fs::path& dir, const std::string& scene) {
  const fs::path run = dir / "earlier";
  write_text(run / "run.json", fmt::format(R"({{"run_id": "x", "scene": "{}"}})", scene));
  write_text(run / "model" / "checkpoint.bin", "model");
  write_text(run / "logs" / "mapping.log", "old log");
  return run;
}

void expect_untouched(const fs::path& run, const std::string& scene) {
  EXPECT_EQ(read_text(run / "run.json"), fmt::format(R"({{"run_id": "x", "scene": "{}"}})", scene));
  EXPECT_EQ(read_text(run / "model" / "checkpoint.bin"), "model");
  EXPECT_EQ(read_text(run / "logs" / "mapping.log"), "old log");
  EXPECT_FALSE(fs::exists(run / "logs" / "pids"));
  EXPECT_FALSE(fs::exists(run / "processes.json"));
}

TEST(FrontDoor, OutHoldsAnEarlierRun) {
  const fs::path dir = case_dir("out_earlier");
  const fs::path run = earlier_run(dir, "chair");
  Result r = launch(dir, {"--scene", "chair", "--out", run.string()});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("holds an earlier run (run.json, model, logs): give a new folder, or --resume"), std::string::npos) << r.err;
  expect_untouched(run, "chair");
  // --resume on another scene's run, or on a folder with no checkpoint, or without --out.
  r = launch(dir, {"--scene", "bunny", "--out", run.string(), "--resume"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("is a run of scene 'chair', not 'bunny'"), std::string::npos) << r.err;
  expect_untouched(run, "chair");
  fs::create_directories(dir / "empty");
  r = launch(dir, {"--scene", "chair", "--out", (dir / "empty").string(), "--resume"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("holds no model checkpoint (model/checkpoint.bin) to resume from"), std::string::npos) << r.err;
  r = launch(dir, {"--scene", "chair", "--resume", "--out", ""});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--resume: give the earlier run's folder with --out"), std::string::npos) << r.err;
  // A folder of something else.
  write_text(dir / "photos" / "a.jpg", "jpg");
  r = launch(dir, {"--scene", "chair", "--out", (dir / "photos").string()});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("is not empty"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "photos" / "logs"));
}

// The model version registration's log gives on the line matched by `pattern` (its first group);
// -1 when no line matches. The last match counts (a resumed run's log follows the first run's).
long long model_version(const fs::path& log, const std::string& pattern) {
  const std::string text = read_text(log);
  const std::regex re(pattern);
  long long v = -1;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it)
    v = std::stoll((*it)[1].str());
  return v;
}

// --resume reloads the earlier run's model: registration starts at the version the first run ended
// with, and the resumed run fuses onto it.
TEST(FrontDoor, ResumeGoesOnFromTheEarlierRunsModel) {
  const fs::path dir = case_dir("resume");
  const fs::path run = dir / "run";
  Result r = launch(dir, {"--scene", "bunny", "--max-views", "2", "--no-record", "--no-report"});
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const long long ended = model_version(run / "logs" / "registration.log", R"(stopping: model v(\d+),)");
  ASSERT_GT(ended, 0) << read_text(run / "logs" / "registration.log");
  r = launch(dir, {"--scene", "bunny", "--max-views", "2", "--no-record", "--no-report"});
  EXPECT_EQ(r.code, 2) << "an earlier run's folder needs --resume: " << r.err;
  r = launch(dir, {"--scene", "bunny", "--max-views", "2", "--no-record", "--no-report", "--resume"});
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const fs::path log = run / "logs" / "registration.log";
  EXPECT_EQ(model_version(log, R"(model v(\d+); ready)"), ended) << read_text(log);
  EXPECT_GT(model_version(log, R"(stopping: model v(\d+),)"), ended) << read_text(log);
}

// ---- at run time ---------------------------------------------------------------------------------

// A bin folder holding vantage_launch and the real services, except `fake`, a script.
fs::path bin_with_fake(const fs::path& dir, const std::string& fake, const std::string& script) {
  const fs::path bin = dir / "bin";
  fs::create_directories(bin);
  fs::copy_file(kBin / "vantage_launch", bin / "vantage_launch");
  for (const auto& e : fs::directory_iterator(kBin)) {
    const auto name = e.path().filename().string();
    if (name.rfind("vantage_", 0) == 0 && name != "vantage_launch" && name != fake) fs::create_symlink(e.path(), bin / name);
  }
  write_text(bin / fake, "#!/bin/sh\n" + script);
  fs::permissions(bin / fake, fs::perms::owner_all);
  return bin;
}

TEST(FrontDoor, AServiceThatFailsIsNamedWithTheEndOfItsLog) {
  const fs::path dir = case_dir("service_fails");
  const fs::path bin = bin_with_fake(dir, "vantage_mapping",
                                     "for i in 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25; do echo \"line $i\"; done\n"
                                     "echo 'mapping: the map file cannot be opened' >&2\nexit 3\n");
  const Result r = run({(bin / "vantage_launch").string(), "--scene", "chair", "--only", "mapping", "--no-record", "--no-report",
                        "--out", (dir / "run").string()},
                       dir);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("mapping exited early with code 3: stopping the run; the end of " + (dir / "run/logs/mapping.log").string()),
            std::string::npos) << r.err;
  EXPECT_NE(r.err.find("  | mapping: the map file cannot be opened\n"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("  | line 25\n"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("  | line 5\n"), std::string::npos) << "more than the last 20 lines: " << r.err;
}

std::vector<pid_t> pids_of(const fs::path& run) {
  std::vector<pid_t> pids;
  std::ifstream in(run / "logs" / "pids");
  std::string name;
  pid_t pid = -1;
  while (in >> name >> pid) pids.push_back(pid);
  return pids;
}

TEST(FrontDoor, ServicesDieWithTheirLauncher) {
  const fs::path dir = case_dir("sigkill");
  const pid_t launcher = start({(kBin / "vantage_launch").string(), "--scene", "chair", "--only", "arm_sim", "mapping", "recorder",
                                "--no-report", "--out", (dir / "run").string()},
                               dir / "stdout.txt", dir / "stderr.txt");
  vantage::test::wait_until([&] { return pids_of(dir / "run").size() >= 3; }, std::chrono::seconds(60),
                            std::chrono::milliseconds(50));
  const auto pids = pids_of(dir / "run");
  ASSERT_EQ(pids.size(), 3u) << read_text(dir / "stderr.txt");
  // A process is its pid and its start time: other tests start processes all the while, and a pid
  // freed by a service can be handed to one of theirs.
  const auto started = [](pid_t p) -> std::string {
    const std::string stat = read_text(fmt::format("/proc/{}/stat", p));
    const auto close = stat.rfind(')');
    if (close == std::string::npos) return "";
    std::istringstream fields(stat.substr(close + 2));
    std::string field;
    for (int i = 3; i <= 22 && fields >> field; ++i) {}  // field 22: start time
    return field;
  };
  std::vector<std::string> start_times;
  for (pid_t p : pids) {
    EXPECT_TRUE(alive(p)) << p;
    start_times.push_back(started(p));
  }
  ASSERT_EQ(kill(launcher, SIGKILL), 0);
  waitpid(launcher, nullptr, 0);
  // Each gets SIGTERM from the kernel as its parent dies, and stops (a bounded wait, not a timing).
  const auto still_running = [&](std::size_t i) {
    // A dead child of a dead parent is reaped by init; a zombie would still answer kill(0).
    const pid_t p = pids[i];
    return alive(p) && started(p) == start_times[i] && read_text(fmt::format("/proc/{}/stat", p)).find(") Z ") == std::string::npos;
  };
  const auto any_alive = [&] {
    for (std::size_t i = 0; i < pids.size(); ++i)
      if (still_running(i)) return true;
    return false;
  };
  vantage::test::wait_until([&] { return !any_alive(); }, std::chrono::seconds(60), std::chrono::milliseconds(100));
  for (std::size_t i = 0; i < pids.size(); ++i)
    EXPECT_FALSE(still_running(i)) << pids[i] << ": " << read_text(fmt::format("/proc/{}/cmdline", pids[i]));
}

TEST(FrontDoor, AnotherRunOnTheDomainStopsTheRun) {
  const fs::path dir = case_dir("foreign_run");
  const int domain = vantage::dds::test_domain_id();  // ours, so the launcher may use it (its parent holds it)
  const pid_t launcher = start({(kBin / "vantage_launch").string(), "--scene", "chair", "--only", "mapping", "--no-record",
                                "--no-report", "--domain", std::to_string(domain), "--out", (dir / "run").string()},
                               dir / "stdout.txt", dir / "stderr.txt");
  // Another run's mapping, as if on another host.
  vantage::dds::Participant participant(vantage::dds::ParticipantOptions().with_name("other").with_domain(domain));
  vantage::dds::StatusPublisher status(participant, "mapping", "");
  status.set_run_id("chair-other-run");
  std::optional<int> code;
  const auto deadline = Clock::now() + std::chrono::seconds(90);
  while (!code && Clock::now() < deadline) {
    status.set_state(vantage::msg::kStateReady, std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
    int s = 0;
    if (waitpid(launcher, &s, WNOHANG) == launcher) code = WIFEXITED(s) ? WEXITSTATUS(s) : 128 + WTERMSIG(s);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  if (!code) {
    kill(launcher, SIGKILL);
    waitpid(launcher, nullptr, 0);
  }
  ASSERT_TRUE(code.has_value()) << "the launcher did not stop";
  EXPECT_EQ(*code, 2);
  const std::string err = read_text(dir / "stderr.txt");
  EXPECT_NE(err.find(fmt::format("another run publishes on DDS domain {}: its mapping (run chair-other-run)", domain)),
            std::string::npos) << err;
}

// ---- vantage_report ------------------------------------------------------------------------------

TEST(FrontDoor, ReportRefusesAnotherScenesGroundTruth) {
  const fs::path dir = case_dir("report_scene");
  const fs::path run_dir = dir / "run";
  // A bunny run's record, as the coordinator writes it, and its good report.
  vantage::coordinator::ReportInput record;
  record.run_id = "bunny-1";
  record.scene = "bunny";
  record.run.termination = "view budget";
  write_text(run_dir / "run.json", vantage::coordinator::report_json(record) + "\n");
  write_text(run_dir / "report.json", "the good report");
  const Result r = run({(kBin / "vantage_report").string(), "--scene", "chair", "--run-dir", run_dir.string()}, dir);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE((r.out + r.err).find("the run is of scene 'bunny', not 'chair' (--scene chair): give the run's scene"),
            std::string::npos) << r.out << r.err;
  EXPECT_EQ(read_text(run_dir / "report.json"), "the good report");
  EXPECT_FALSE(fs::exists(run_dir / "report.html"));
}

}  // namespace

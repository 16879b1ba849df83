// The shared service runtime: the common flags, the parse, and the one catch ladder's exit codes.
#include "vantage/node/runtime.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "vantage/core/error.hpp"

using namespace vantage;

namespace {

// argv for CLI11 from words (the first is the program).
struct Argv {
  explicit Argv(std::vector<std::string> words) : words_(std::move(words)) {
    for (auto& w : words_) ptrs_.push_back(w.data());
  }
  int argc() const { return static_cast<int>(ptrs_.size()); }
  char** argv() { return ptrs_.data(); }

 private:
  std::vector<std::string> words_;
  std::vector<char*> ptrs_;
};

std::optional<int> parse(node::CommonOptions& o, std::vector<std::string> words, const node::CommonHelp& help = {}) {
  CLI::App app{"test"};
  node::add_common_options(app, o, help);
  words.insert(words.begin(), "vantage_test");
  Argv a(std::move(words));
  return node::parse(app, a.argc(), a.argv());
}

}  // namespace

TEST(NodeRuntime, TheCommonFlagsParseIntoOneTypedStruct) {
  node::CommonOptions o;
  const auto code = parse(o, {"--scene", "bunny", "--out", "/tmp/x", "--domain", "42", "--run-id", "r1", "--seed", "7",
                              "--deterministic"});
  EXPECT_FALSE(code.has_value());
  EXPECT_EQ(o.scene, "bunny");
  EXPECT_EQ(o.out, std::filesystem::path("/tmp/x"));
  EXPECT_EQ(o.domain, 42);
  EXPECT_EQ(o.run_id, "r1");
  ASSERT_TRUE(o.seed.has_value());
  EXPECT_EQ(*o.seed, 7u);
  EXPECT_TRUE(o.deterministic);
}

TEST(NodeRuntime, DefaultsWhenAFlagIsNotGiven) {
  node::CommonOptions o;
  EXPECT_FALSE(parse(o, {"--scene", "bunny"}).has_value());
  EXPECT_EQ(o.domain, -1);
  EXPECT_TRUE(o.run_id.empty());  // a process started by hand belongs to no run
  EXPECT_FALSE(o.seed.has_value());  // each service keeps its own default
  EXPECT_FALSE(o.deterministic);
  EXPECT_TRUE(o.out.empty());
}

TEST(NodeRuntime, BadFlagsExitWithTheConfigCode) {
  node::CommonOptions o;
  EXPECT_EQ(parse(o, {}), node::kExitConfig);                                      // --scene is required
  EXPECT_EQ(parse(o, {"--scene", "bunny", "--sede", "1"}), node::kExitConfig);     // a typo
  EXPECT_EQ(parse(o, {"--scene", "bunny", "--seed", "-3"}), node::kExitConfig);    // not a seed
  EXPECT_EQ(parse(o, {"--scene", "bunny", "--domain", "233"}), node::kExitConfig); // beyond Fast DDS's ids
  EXPECT_EQ(parse(o, {"--help"}), node::kExitOk);
}

TEST(NodeRuntime, TheSceneMayBeOptional) {
  node::CommonOptions o;
  EXPECT_FALSE(parse(o, {"--run-id", "r"}, {.scene_required = false}).has_value());
  EXPECT_TRUE(o.scene.empty());
}

TEST(NodeRuntime, TheCatchLadderGivesTheDocumentedCodes) {
  EXPECT_EQ(node::run("test", [] { return node::kExitModelStalled; }), node::kExitModelStalled);
  EXPECT_EQ(node::run("test", []() -> int { throw ConfigError("a bad key"); }), node::kExitConfig);
  EXPECT_EQ(node::run("test", []() -> int { throw StartupError("cannot create the participant"); }),
            node::kExitDdsStartup);
  EXPECT_EQ(node::run("test", []() -> int { throw std::runtime_error("a write failed"); }), node::kExitError);
  EXPECT_EQ(node::run("test", []() -> int { throw 42; }), node::kExitError);
  // The codes the launcher and systemd tell apart are all different.
  const std::set<int> codes = {node::kExitOk,          node::kExitError,        node::kExitConfig,
                               node::kExitRunFailed,   node::kExitModelStalled, node::kExitDdsStartup};
  EXPECT_EQ(codes.size(), 6u);
}

TEST(NodeRuntime, AFailureIsOneLineNamingTheProcess) {
  testing::internal::CaptureStderr();
  node::run("mapping", []() -> int { throw std::runtime_error("a write failed"); });
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "vantage_mapping: unexpected: a write failed\n");
  testing::internal::CaptureStderr();
  node::run("mapping", []() -> int { throw StartupError("cannot create the participant"); });
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "vantage_mapping: DDS start-up failed: cannot create the participant\n");
}

// --security-dir reaches every participant of the process through the environment (dds/security.hpp).
TEST(NodeRuntime, SecurityDirIsPutInTheEnvironmentAndMustExist) {
  ::unsetenv("VANTAGE_DDS_SECURITY_DIR");
  node::CommonOptions plain;
  EXPECT_FALSE(parse(plain, {"--scene", "bunny"}).has_value());
  EXPECT_TRUE(plain.security_dir.empty());
  EXPECT_EQ(std::getenv("VANTAGE_DDS_SECURITY_DIR"), nullptr);

  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  node::CommonOptions o;
  EXPECT_FALSE(parse(o, {"--scene", "bunny", "--security-dir", dir.string()}).has_value());
  EXPECT_EQ(o.security_dir, dir);
  ASSERT_NE(std::getenv("VANTAGE_DDS_SECURITY_DIR"), nullptr);
  EXPECT_EQ(std::string(std::getenv("VANTAGE_DDS_SECURITY_DIR")), dir.string());
  ::unsetenv("VANTAGE_DDS_SECURITY_DIR");

  node::CommonOptions missing;
  EXPECT_EQ(parse(missing, {"--scene", "bunny", "--security-dir", "/nonexistent/identity"}), node::kExitConfig);
  EXPECT_EQ(std::getenv("VANTAGE_DDS_SECURITY_DIR"), nullptr);
}

namespace {

// A service as serve() takes it: one flag of its own, a body that reports what it was given.
struct EchoService {
  static constexpr std::string_view kName = "echo";
  static constexpr std::string_view kAbout = "a test service";
  static node::CommonHelp help() { return {.scene_required = false}; }
  void add_flags(CLI::App& app) { app.add_option("--times", times)->check(CLI::Range(1, 3)); }
  int run(const node::CommonOptions& common) {
    if (common.scene == "throw") throw ConfigError("scene 'throw': no such scene");
    return times * 10 + static_cast<int>(common.seed.value_or(0));
  }
  int times = 1;
};
static_assert(node::Service<EchoService>);

int serve_echo(std::vector<std::string> words) {
  words.insert(words.begin(), "vantage_echo");
  Argv a(std::move(words));
  return node::serve<EchoService>(a.argc(), a.argv());
}

}  // namespace

TEST(NodeRuntime, ServeParsesTheCommonAndTheServicesFlagsThenRunsItsBody) {
  EXPECT_EQ(serve_echo({}), 10);
  EXPECT_EQ(serve_echo({"--times", "2", "--seed", "3"}), 23);
  testing::internal::CaptureStdout();
  EXPECT_EQ(serve_echo({"--help"}), node::kExitOk);
  const std::string help = testing::internal::GetCapturedStdout();
  EXPECT_NE(help.find("a test service"), std::string::npos) << help;
  EXPECT_NE(help.find("--times"), std::string::npos) << help;
  EXPECT_NE(help.find("--run-id"), std::string::npos) << help;
  testing::internal::CaptureStderr();
  EXPECT_EQ(serve_echo({"--times", "9"}), node::kExitConfig);
  EXPECT_EQ(serve_echo({"--scene", "throw"}), node::kExitConfig);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("--times"), std::string::npos) << err;
  EXPECT_NE(err.find("vantage_echo: scene 'throw': no such scene\n"), std::string::npos) << err;
}

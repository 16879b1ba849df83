#include "vantage/node/runtime.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <cstdlib>
#include <exception>

#include "vantage/core/error.hpp"
#include "vantage/dds/security.hpp"
#include "vantage/dds/wait_loop.hpp"

namespace vantage::node {

void add_common_options(CLI::App& app, CommonOptions& o, const CommonHelp& help) {
  const auto or_default = [](const std::string& text, const char* fallback) { return text.empty() ? std::string(fallback) : text; };
  auto* scene = app.add_option("--scene", o.scene, or_default(help.scene, "scene file or name (config/scenes/<name>.yaml)"));
  if (help.scene_required) scene->required();
  app.add_option("--out", o.out, or_default(help.out, "run output folder"));
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(-1, 232));
  app.add_option("--run-id", o.run_id, "run id for message headers (one per run, shared by every host)");
  app.add_option("--seed", o.seed, or_default(help.seed, "unused here (the launcher passes it to every service)"))
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--deterministic", o.deterministic,
               or_default(help.deterministic, "accepted like every service: this one's work is fixed already"));
  // The environment, not an argument, carries it to the participants: they are made deep in each
  // service's node code, and the name is the one tools and tests set (dds/security.hpp).
  app.add_option("--security-dir", o.security_dir,
                 "DDS Security identity folder of this process (deploy/security/make_identities.sh; default: plain DDS)")
      ->check(CLI::ExistingDirectory)
      ->each([](const std::string& dir) { ::setenv(dds::security::kSecurityDirEnv, dir.c_str(), 1); });
}

std::optional<int> parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return std::nullopt;
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);  // CLI11's message and the usage line, on stderr
    return kExitConfig;
  }
}

int run(std::string_view name, const std::function<int()>& body) { return run_main(name, body); }

dds::ParticipantOptions participant_options(const CommonOptions& common, std::string_view name) {
  return dds::ParticipantOptions().with_name(std::string(name)).with_domain(common.domain);
}

dds::Participant join_domain(const CommonOptions& common, std::string_view name) {
  dds::install_signal_handlers();
  return dds::Participant(participant_options(common, name));
}

scene::SceneSetup load_setup(const CommonOptions& common) {
  return scene::load_scene_setup(scene::resolve_scene_path(common.scene));
}

}  // namespace vantage::node

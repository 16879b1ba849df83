#include "vantage/dds/security.hpp"

#include <fmt/format.h>

#include <fstream>

#include "vantage/core/error.hpp"
#include "vantage/dds/topics.hpp"

namespace vantage::dds::security {
namespace {

namespace t = topics;

std::vector<std::string_view> every_topic() {
  std::vector<std::string_view> names;
  t::for_each([&](const auto& topic) { names.push_back(topic.name); });
  return names;
}

std::string topic_list(const std::vector<std::string_view>& names, std::string_view indent) {
  std::string out;
  for (const auto name : names) out += fmt::format("{}<topic>{}</topic>\n", indent, name);
  return out;
}

}  // namespace

const std::vector<Grant>& grants() {
  // What each process's node code creates (writer / reader), and nothing more: docs/architecture.md's
  // topic table, checked against it by tests/unit/dds/security_policy_test.cpp.
  static const std::vector<Grant> table = {
      {"arm_sim", "the simulated arm",
       {t::kJointState.name, t::kTrueJointState.name, t::kMotionResult.name, t::kStatus.name},
       {t::kTrajectory.name}},
      {"sensor_sim", "the simulated range sensor",
       {t::kRangeImage.name, t::kStatus.name},
       {t::kScanRequest.name, t::kJointState.name, t::kTrueJointState.name}},
      // The hardware driver turns joint 6 itself for a sweep: the one writer of trajectories besides
      // the coordinator, and of motion requests (kPlanSweep).
      {"scip", "the SCIP 2.0 sensor driver",
       {t::kRangeImage.name, t::kTrajectory.name, t::kPlanRequest.name, t::kStatus.name},
       {t::kScanRequest.name, t::kJointState.name, t::kPlanResult.name, t::kMotionResult.name}},
      {"scip_emulator", "the emulated SCIP device (simulation)",
       {t::kStatus.name},
       {t::kTrueJointState.name}},
      {"mapping", "the workspace map",
       {t::kMapDelta.name, t::kMapSnapshot.name, t::kStatus.name},
       {t::kRangeImage.name, t::kRegisteredScan.name}},
      {"registration", "scan registration and the object model",
       {t::kRegisteredScan.name, t::kModelUpdate.name, t::kStatus.name},
       {t::kRangeImage.name}},
      {"nbv", "the next-best-view search",
       {t::kViewCandidates.name, t::kStatus.name},
       {t::kRangeImage.name, t::kRegisteredScan.name, t::kModelUpdate.name, t::kMapDelta.name, t::kMapSnapshot.name,
        t::kViewPlanRequest.name}},
      {"motion", "the motion planner",
       {t::kPlanResult.name, t::kStatus.name},
       {t::kMapDelta.name, t::kMapSnapshot.name, t::kPlanRequest.name}},
      {"coordinator", "the coordinator (Algorithm 2)",
       {t::kScanRequest.name, t::kViewPlanRequest.name, t::kPlanRequest.name, t::kTrajectory.name, t::kStatus.name},
       {t::kJointState.name, t::kRangeImage.name, t::kMapDelta.name, t::kRegisteredScan.name, t::kModelUpdate.name,
        t::kViewCandidates.name, t::kPlanResult.name, t::kMotionResult.name, t::kStatus.name}},
      // Reads everything (the run's recording), writes nothing but its own heartbeat.
      {"recorder", "the recorder", {t::kStatus.name}, every_topic()},
      {"launcher", "vantage_launch's watch for another run on the domain", {}, {t::kStatus.name}},
      {"monitor", "vantage_monitor",
       {},
       {t::kStatus.name, t::kRangeImage.name, t::kMapDelta.name, t::kRegisteredScan.name, t::kViewCandidates.name,
        t::kPlanResult.name, t::kMotionResult.name}},
  };
  return table;
}

constexpr std::string_view kTestPing = "vantage/test/ping";
constexpr std::string_view kTestPong = "vantage/test/pong";

const std::vector<Grant>& test_grants() {
  static const std::vector<Grant> table = {
      {"test_ping", "a benchmark's sender (test CA only)", {kTestPing}, {kTestPong}},
      {"test_echo", "a benchmark's echo (test CA only)", {kTestPong}, {kTestPing}},
  };
  return table;
}

const Grant* find_grant(std::string_view identity, bool with_test) {
  for (const auto& g : grants())
    if (g.identity == identity) return &g;
  if (with_test)
    for (const auto& g : test_grants())
      if (g.identity == identity) return &g;
  return nullptr;
}

// One RDN only: Fast DDS compares the permissions' subject_name with the certificate's subject as
// distinguished names, and a single CN leaves no attribute order to get wrong.
std::string subject_name(std::string_view identity) { return fmt::format("CN=vantage.{}", identity); }

// Topic discovery goes over the plain builtin endpoints (enable_discovery_protection false). It was
// turned off while secure pairs were left unmatched (5 of 12 short runs with it on, 7 of 29 off):
// that was Fast DDS 2.9.1's race in matching handshake endpoints, since avoided (participant.cpp),
// and protection was not tried again. Those messages go only to authenticated participants, and
// RTPS-message protection encrypts them on the wire anyway.
std::string governance_xml(bool with_test) {
  std::vector<std::string_view> names = every_topic();
  if (with_test) names.insert(names.end(), {kTestPing, kTestPong});
  std::string rules;
  for (const auto name : names) {
    rules += fmt::format(
        "        <topic_rule>\n"
        "          <topic_expression>{}</topic_expression>\n"
        "          <enable_discovery_protection>false</enable_discovery_protection>\n"
        "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
        "          <enable_read_access_control>true</enable_read_access_control>\n"
        "          <enable_write_access_control>true</enable_write_access_control>\n"
        "          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>\n"
        "          <data_protection_kind>ENCRYPT</data_protection_kind>\n"
        "        </topic_rule>\n",
        name);
  }
  return fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<!-- Vantage domain governance (generated from common/dds/src/security.cpp; docs/security.md) -->\n"
      "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n"
      "     xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_governance.xsd\">\n"
      "  <domain_access_rules>\n"
      "    <domain_rule>\n"
      "      <domains>\n"
      "        <id_range><min>{}</min><max>{}</max></id_range>\n"
      "      </domains>\n"
      "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
      "      <enable_join_access_control>true</enable_join_access_control>\n"
      "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
      "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
      "      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>\n"
      "      <topic_access_rules>\n"
      "{}"
      "      </topic_access_rules>\n"
      "    </domain_rule>\n"
      "  </domain_access_rules>\n"
      "</dds>\n",
      kMinDomain, kMaxDomain, rules);
}

std::string permissions_xml(const Grant& grant, std::string_view not_before, std::string_view not_after) {
  std::string rule;
  if (!grant.publish.empty())
    rule += fmt::format("        <publish>\n          <topics>\n{}          </topics>\n        </publish>\n",
                        topic_list(grant.publish, "            "));
  if (!grant.subscribe.empty())
    rule += fmt::format("        <subscribe>\n          <topics>\n{}          </topics>\n        </subscribe>\n",
                        topic_list(grant.subscribe, "            "));
  return fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<!-- Vantage permissions of {} ({}), generated from common/dds/src/security.cpp -->\n"
      "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n"
      "     xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd\">\n"
      "  <permissions>\n"
      "    <grant name=\"vantage.{}\">\n"
      "      <subject_name>{}</subject_name>\n"
      "      <validity>\n"
      "        <not_before>{}</not_before>\n"
      "        <not_after>{}</not_after>\n"
      "      </validity>\n"
      "      <allow_rule>\n"
      "        <domains>\n"
      "          <id_range><min>{}</min><max>{}</max></id_range>\n"
      "        </domains>\n"
      "{}"
      "      </allow_rule>\n"
      "      <default>DENY</default>\n"
      "    </grant>\n"
      "  </permissions>\n"
      "</dds>\n",
      grant.identity, grant.what, grant.identity, subject_name(grant.identity), not_before, not_after, kMinDomain,
      kMaxDomain, rule);
}

IdentityFiles identity_files(const std::filesystem::path& dir) {
  IdentityFiles f{dir / "ca.pem", dir / "cert.pem", dir / "key.pem", dir / "governance.p7s", dir / "permissions.p7s",
                  dir / "permissions_ca.pem"};
  if (!std::filesystem::exists(f.permissions_ca)) f.permissions_ca = f.ca;
  if (!std::filesystem::is_directory(dir)) {
    throw ConfigError(fmt::format("{}: not a DDS Security identity folder (deploy/security/make_identities.sh makes one "
                                  "per service)", dir.string()));
  }
  for (const auto* p : {&f.ca, &f.certificate, &f.private_key, &f.governance, &f.permissions, &f.permissions_ca}) {
    if (!std::ifstream(*p)) {
      throw ConfigError(fmt::format("{}: missing or unreadable, needed for DDS Security (identity folder {})",
                                    p->string(), dir.string()));
    }
  }
  return f;
}

std::vector<std::pair<std::string, std::string>> participant_properties(const std::filesystem::path& dir) {
  const IdentityFiles f = identity_files(std::filesystem::absolute(dir));
  const auto uri = [](const std::filesystem::path& p) { return "file://" + p.string(); };
  return {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", uri(f.ca)},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", uri(f.certificate)},
      {"dds.sec.auth.builtin.PKI-DH.private_key", uri(f.private_key)},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca", uri(f.permissions_ca)},
      {"dds.sec.access.builtin.Access-Permissions.governance", uri(f.governance)},
      {"dds.sec.access.builtin.Access-Permissions.permissions", uri(f.permissions)},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
}

}  // namespace vantage::dds::security

// The permission table (least privilege) against the code's topic table (topics.hpp) and the
// documented producers and consumers (docs/architecture.md), and the documents made from it.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "vantage/dds/security.hpp"
#include "vantage/dds/topics.hpp"

namespace sec = vantage::dds::security;
namespace topics = vantage::dds::topics;
using Names = std::set<std::string>;

namespace {

Names every_topic() {
  Names names;
  topics::for_each([&](const auto& t) { names.insert(std::string(t.name)); });
  return names;
}

// Identities that may publish (or subscribe to) `topic`.
Names holders(std::string_view topic, bool publish) {
  Names out;
  for (const auto& g : sec::grants()) {
    const auto& list = publish ? g.publish : g.subscribe;
    if (std::find(list.begin(), list.end(), topic) != list.end()) out.insert(std::string(g.identity));
  }
  return out;
}

// The names in one producer / consumer cell of architecture.md: "sensor_sim or scip, coordinator",
// "coordinator, scip (the sweep's turn)", "every service".
Names cell_names(std::string cell) {
  cell = std::regex_replace(cell, std::regex(R"(\([^)]*\))"), "");
  Names out;
  if (cell.find("every service") != std::string::npos) {
    for (const auto& g : sec::grants())
      if (g.identity != "launcher" && g.identity != "monitor") out.insert(std::string(g.identity));
    return out;
  }
  const std::regex word(R"([a-z_]+)");
  for (auto it = std::sregex_iterator(cell.begin(), cell.end(), word); it != std::sregex_iterator(); ++it) {
    if (it->str() != "or") out.insert(it->str());
  }
  return out;
}

struct DocRow {
  Names producers, consumers;
};

std::map<std::string, DocRow> architecture_topic_table() {
  std::ifstream in(VANTAGE_ARCHITECTURE_MD);
  std::map<std::string, DocRow> rows;
  const std::regex row(R"(^\| `(vantage/[^`]+)` \|[^|]*\|[^|]*\|([^|]*)\|([^|]*)\|\s*$)");
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_match(line, m, row)) rows[m[1]] = {cell_names(m[2]), cell_names(m[3])};
  }
  return rows;
}

}  // namespace

TEST(SecurityPolicy, EveryGrantNamesOnlyTopicsOfTopicsHpp) {
  const Names known = every_topic();
  for (const auto& g : sec::grants()) {
    for (const auto t : g.publish) EXPECT_TRUE(known.contains(std::string(t))) << g.identity << " publishes " << t;
    for (const auto t : g.subscribe) EXPECT_TRUE(known.contains(std::string(t))) << g.identity << " subscribes to " << t;
  }
}

TEST(SecurityPolicy, EveryTopicHasAWriterAndAReader) {
  for (const auto& t : every_topic()) {
    EXPECT_FALSE(holders(t, true).empty()) << t << ": no identity may publish it";
    EXPECT_FALSE(holders(t, false).empty()) << t << ": no identity may read it";
  }
}

TEST(SecurityPolicy, OnlyTheNamedProcessesWriteTheCommandsAndTheData) {
  EXPECT_EQ(holders(topics::kTrajectory.name, true), (Names{"coordinator", "scip"}));
  EXPECT_EQ(holders(topics::kTrajectory.name, false), (Names{"arm_sim", "recorder"}));
  EXPECT_EQ(holders(topics::kScanRequest.name, true), (Names{"coordinator"}));
  EXPECT_EQ(holders(topics::kViewPlanRequest.name, true), (Names{"coordinator"}));
  EXPECT_EQ(holders(topics::kPlanRequest.name, true), (Names{"coordinator", "scip"}));
  EXPECT_EQ(holders(topics::kRangeImage.name, true), (Names{"sensor_sim", "scip"}));
  EXPECT_EQ(holders(topics::kMapDelta.name, true), (Names{"mapping"}));
  EXPECT_EQ(holders(topics::kMapSnapshot.name, true), (Names{"mapping"}));
  EXPECT_EQ(holders(topics::kJointState.name, true), (Names{"arm_sim"}));
  // Ground truth stays between the simulators (and the recording).
  EXPECT_EQ(holders(topics::kTrueJointState.name, true), (Names{"arm_sim"}));
  EXPECT_EQ(holders(topics::kTrueJointState.name, false), (Names{"sensor_sim", "scip_emulator", "recorder"}));
}

TEST(SecurityPolicy, TheRecorderReadsEverythingAndWritesOnlyItsHeartbeat) {
  const sec::Grant* recorder = sec::find_grant("recorder");
  ASSERT_NE(recorder, nullptr);
  EXPECT_EQ(Names(recorder->subscribe.begin(), recorder->subscribe.end()), every_topic());
  EXPECT_EQ(Names(recorder->publish.begin(), recorder->publish.end()), (Names{std::string(topics::kStatus.name)}));
  for (const char* reader_only : {"launcher", "monitor"}) {
    ASSERT_NE(sec::find_grant(reader_only), nullptr) << reader_only;
    EXPECT_TRUE(sec::find_grant(reader_only)->publish.empty()) << reader_only;
  }
  EXPECT_EQ(sec::find_grant("nobody"), nullptr);
  EXPECT_EQ(sec::find_grant("test_ping"), nullptr);  // benchmark identities only when asked for
  EXPECT_NE(sec::find_grant("test_ping", true), nullptr);
}

// The documented producers are exactly the identities that may publish; the documented consumers
// may subscribe, and besides them only the recorder and the tools (launcher, monitor) do.
TEST(SecurityPolicy, MatchesTheTopicTableOfArchitectureMd) {
  const auto doc = architecture_topic_table();
  ASSERT_EQ(doc.size(), static_cast<std::size_t>(topics::kCount)) << VANTAGE_ARCHITECTURE_MD;
  const Names tools = {"recorder", "launcher", "monitor"};
  for (const auto& t : every_topic()) {
    ASSERT_TRUE(doc.contains(t)) << t << " is not in the topic table of " << VANTAGE_ARCHITECTURE_MD;
    const DocRow& row = doc.at(t);
    EXPECT_EQ(holders(t, true), row.producers) << t;
    const Names readers = holders(t, false);
    for (const auto& c : row.consumers) EXPECT_TRUE(readers.contains(c)) << t << ": documented consumer " << c << " may not read it";
    for (const auto& r : readers)
      EXPECT_TRUE(row.consumers.contains(r) || tools.contains(r)) << t << ": " << r << " may read it, but is not a documented consumer";
  }
}

TEST(SecurityPolicy, TheGovernanceRejectsStrangersAndEncryptsEveryTopic) {
  const std::string xml = sec::governance_xml();
  EXPECT_NE(xml.find("<allow_unauthenticated_participants>false</allow_unauthenticated_participants>"), std::string::npos);
  EXPECT_NE(xml.find("<enable_join_access_control>true</enable_join_access_control>"), std::string::npos);
  EXPECT_NE(xml.find("<discovery_protection_kind>ENCRYPT</discovery_protection_kind>"), std::string::npos);
  EXPECT_NE(xml.find("<liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>"), std::string::npos);
  EXPECT_NE(xml.find("<rtps_protection_kind>ENCRYPT</rtps_protection_kind>"), std::string::npos);
  const auto count = [&](const std::string& what) {
    std::size_t n = 0;
    for (auto p = xml.find(what); p != std::string::npos; p = xml.find(what, p + 1)) ++n;
    return n;
  };
  const auto n = static_cast<std::size_t>(topics::kCount);
  EXPECT_EQ(count("<topic_rule>"), n);
  EXPECT_EQ(count("<data_protection_kind>ENCRYPT</data_protection_kind>"), n);
  EXPECT_EQ(count("<metadata_protection_kind>ENCRYPT</metadata_protection_kind>"), n);
  EXPECT_EQ(count("<enable_read_access_control>true</enable_read_access_control>"), n);
  EXPECT_EQ(count("<enable_write_access_control>true</enable_write_access_control>"), n);
  EXPECT_EQ(count("<enable_liveliness_protection>true</enable_liveliness_protection>"), n);
  // Fast DDS 2.9.1 left secure endpoints unmatched with topic discovery protection (security.cpp).
  EXPECT_EQ(count("<enable_discovery_protection>false</enable_discovery_protection>"), n);
  for (const auto& t : every_topic()) EXPECT_NE(xml.find("<topic_expression>" + t + "</topic_expression>"), std::string::npos) << t;
  EXPECT_EQ(xml.find("vantage/test/"), std::string::npos);
  EXPECT_NE(sec::governance_xml(true).find("<topic_expression>vantage/test/ping</topic_expression>"), std::string::npos);
}

TEST(SecurityPolicy, APermissionsDocumentAllowsItsGrantAndDeniesTheRest) {
  const sec::Grant* arm = sec::find_grant("arm_sim");
  ASSERT_NE(arm, nullptr);
  const std::string xml = sec::permissions_xml(*arm, "2026-12-25T00:00:00", "2027-12-25T00:00:00");
  EXPECT_NE(xml.find("<subject_name>CN=vantage.arm_sim</subject_name>"), std::string::npos);
  EXPECT_NE(xml.find("<not_before>2026-12-25T00:00:00</not_before>"), std::string::npos);
  EXPECT_NE(xml.find("<not_after>2027-12-25T00:00:00</not_after>"), std::string::npos);
  EXPECT_NE(xml.find("<default>DENY</default>"), std::string::npos);
  EXPECT_EQ(xml.find("<deny_rule>"), std::string::npos);
  // The arm reads trajectories; it writes none.
  const auto publish = xml.substr(xml.find("<publish>"), xml.find("</publish>") - xml.find("<publish>"));
  const auto subscribe = xml.substr(xml.find("<subscribe>"), xml.find("</subscribe>") - xml.find("<subscribe>"));
  EXPECT_EQ(publish.find("vantage/arm/trajectory"), std::string::npos);
  EXPECT_NE(subscribe.find("<topic>vantage/arm/trajectory</topic>"), std::string::npos);
  EXPECT_NE(publish.find("<topic>vantage/arm/joint_state</topic>"), std::string::npos);
  // A grant without writers has no publish section at all.
  const std::string launcher = sec::permissions_xml(*sec::find_grant("launcher"), "2026-12-25T00:00:00", "2027-12-25T00:00:00");
  EXPECT_EQ(launcher.find("<publish>"), std::string::npos);
  EXPECT_NE(launcher.find("<topic>vantage/status</topic>"), std::string::npos);
}

// vantage_security_policy: the unsigned DDS Security documents from the permission table
// (security.cpp), for deploy/security/make_identities.sh to sign.
//   vantage_security_policy --list [--test]              the identities, one a line
//   vantage_security_policy --out DIR --not-before T --not-after T [--identity NAME ...]
//       writes DIR/governance.xml and DIR/<identity>/permissions.xml (all identities by default;
//       --test adds the benchmark identities, for a test CA only)
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>

#include "vantage/dds/security.hpp"

namespace fs = std::filesystem;
namespace sec = vantage::dds::security;

namespace {

bool write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) {
    std::fprintf(stderr, "vantage_security_policy: %s: cannot write\n", path.c_str());
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Vantage DDS Security documents (governance, permissions) from the permission table"};
  bool list = false;
  fs::path out;
  std::string not_before, not_after;
  std::vector<std::string> identities;
  app.add_flag("--list", list, "print the identities, one a line");
  app.add_option("--out", out, "folder for governance.xml and <identity>/permissions.xml");
  app.add_option("--not-before", not_before, "permissions valid from (UTC, 2026-12-25T00:00:00)");
  app.add_option("--not-after", not_after, "permissions valid until (UTC)");
  app.add_option("--identity", identities, "only these identities (default: all)");
  bool with_test = false;
  app.add_flag("--test", with_test, "also the benchmark identities test_ping and test_echo and their topics (a test CA only)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (list) {
    for (const auto& g : sec::grants()) std::printf("%.*s\n", static_cast<int>(g.identity.size()), g.identity.data());
    if (with_test)
      for (const auto& g : sec::test_grants()) std::printf("%.*s\n", static_cast<int>(g.identity.size()), g.identity.data());
    return 0;
  }
  const std::regex date_time(R"(\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2})");
  if (out.empty() || !std::regex_match(not_before, date_time) || !std::regex_match(not_after, date_time)) {
    std::fprintf(stderr, "vantage_security_policy: give --out DIR, --not-before and --not-after as YYYY-MM-DDThh:mm:ss "
                         "(UTC), or --list\n");
    return 2;
  }
  std::vector<const sec::Grant*> chosen;
  if (identities.empty()) {
    for (const auto& g : sec::grants()) chosen.push_back(&g);
    if (with_test)
      for (const auto& g : sec::test_grants()) chosen.push_back(&g);
  } else {
    for (const auto& name : identities) {
      const sec::Grant* g = sec::find_grant(name, with_test);
      if (g == nullptr) {
        std::fprintf(stderr, "vantage_security_policy: --identity %s: no such identity (--list names them)\n", name.c_str());
        return 2;
      }
      chosen.push_back(g);
    }
  }
  std::error_code ec;
  fs::create_directories(out, ec);
  if (!write_file(out / "governance.xml", sec::governance_xml(with_test))) return 1;
  for (const auto* g : chosen) {
    const fs::path dir = out / std::string(g->identity);
    fs::create_directories(dir, ec);
    if (!write_file(dir / "permissions.xml", sec::permissions_xml(*g, not_before, not_after))) return 1;
  }
  return 0;
}

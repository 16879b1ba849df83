#pragma once
// Test identities for the security tests: make_identities.sh run into a temp folder (the
// deployment's CA and every identity), a second, foreign CA with identities of the same names,
// and helpers to sign documents with either (openssl).

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace vantage::security_testing {

namespace fs = std::filesystem;

inline int run_shell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

inline std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

/// Makes `dir` (removed first) with every identity of the permission table; throws with the log on failure.
inline void make_identities(const fs::path& dir, const std::string& extra = "") {
  fs::remove_all(dir);
  fs::create_directories(dir.parent_path());
  const fs::path log = dir.string() + ".log";
  const std::string command = quoted(fs::path(VANTAGE_SOURCE_DIR) / "deploy/security/make_identities.sh") + " " +
                              quoted(dir) + " --bin " + quoted(VANTAGE_BIN_DIR) + " --days 2 " + extra + " > " +
                              quoted(log) + " 2>&1";
  if (run_shell(command) != 0) {
    std::ifstream in(log);
    throw std::runtime_error("make_identities.sh failed: " + std::string(std::istreambuf_iterator<char>(in), {}));
  }
}

/// Signs `xml` as `out` (S/MIME, as make_identities.sh does) with the CA of `ca_dir` (its ca/).
inline void sign_with(const fs::path& ca_dir, const fs::path& xml, const fs::path& out) {
  const std::string command = "openssl smime -sign -text -in " + quoted(xml) + " -out " + quoted(out) + " -signer " +
                              quoted(ca_dir / "ca" / "ca.pem") + " -inkey " + quoted(ca_dir / "ca" / "ca.key") +
                              " 2>/dev/null";
  if (run_shell(command) != 0) throw std::runtime_error("openssl smime -sign failed for " + xml.string());
}

}  // namespace vantage::security_testing

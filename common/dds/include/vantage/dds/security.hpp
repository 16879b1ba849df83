#pragma once
// DDS Security for Vantage (docs/security.md): which identity may publish and subscribe which
// topic (least privilege, from topics.hpp), the governance and permissions documents generated
// from that table, and the files of one identity folder (deploy/security/make_identities.sh).
// No Fast DDS here: participant.cpp turns an identity folder into the participant's properties.

#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace vantage::dds::security {

/// What one identity may do on the domain. Topics are topics.hpp names; nothing else is allowed.
struct Grant {
  std::string_view identity;                ///< folder and certificate name (CN=vantage.<identity>)
  std::string_view what;                    ///< who holds it, for the documents and docs
  std::vector<std::string_view> publish;    ///< topics it may write
  std::vector<std::string_view> subscribe;  ///< topics it may read
};

/// The permission table: one grant per process that joins the domain (services, the launcher's
/// status watch, the monitor). Each grant is what that process's code creates today.
const std::vector<Grant>& grants();

/// Two identities for benchmarks only (dds_latency_bench's ping and echo on vantage/test/ping and
/// vantage/test/pong), in documents made with --test: never in a deployment's.
const std::vector<Grant>& test_grants();

/// The grant of `identity` (test_grants() too when `with_test`), or nullptr.
const Grant* find_grant(std::string_view identity, bool with_test = false);

/// The certificate subject of an identity, as it appears in its permissions document.
std::string subject_name(std::string_view identity);

/// Domains the documents cover: every id vantage_launch and the tests use.
inline constexpr int kMinDomain = 0;
inline constexpr int kMaxDomain = 232;

/// The domain governance: unauthenticated participants rejected, join access control, every RTPS
/// message and every topic's data and metadata encrypted (AES-GCM), liveliness protected, read and
/// write access control on every topic; `with_test`: also the test topics of test_grants().
std::string governance_xml(bool with_test = false);

/// The permissions document of one grant, valid from `not_before` to `not_after`
/// (XML dateTime, UTC: 2026-12-25T00:00:00).
std::string permissions_xml(const Grant& grant, std::string_view not_before, std::string_view not_after);

/// The files of one identity folder, as make_identities.sh writes them.
struct IdentityFiles {
  std::filesystem::path ca;           ///< ca.pem: the CA that signs identities, governance and permissions
  std::filesystem::path certificate;  ///< cert.pem
  std::filesystem::path private_key;  ///< key.pem
  std::filesystem::path governance;   ///< governance.p7s (S/MIME, signed by the CA)
  std::filesystem::path permissions;  ///< permissions.p7s (S/MIME, signed by the CA)
  /// permissions_ca.pem when the folder has one (a permissions CA apart from the identity CA),
  /// else ca.pem: the CA the governance and every participant's permissions must be signed by.
  std::filesystem::path permissions_ca;
};

/// The files of `dir`. Throws ConfigError naming the folder and the first file missing or unreadable.
IdentityFiles identity_files(const std::filesystem::path& dir);

/// Fast DDS 2.9's participant properties for the builtin plugins (PKI-DH, Access-Permissions,
/// AES-GCM-GMAC) with the files of `dir` (checked as identity_files does).
std::vector<std::pair<std::string, std::string>> participant_properties(const std::filesystem::path& dir);

/// The environment variable that gives a process its identity folder when its options do not
/// (node::add_common_options sets it from --security-dir; tools and tests may set it directly).
inline constexpr const char* kSecurityDirEnv = "VANTAGE_DDS_SECURITY_DIR";

}  // namespace vantage::dds::security

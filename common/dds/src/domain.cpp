#include "vantage/dds/domain.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

namespace vantage::dds {

int reserve_domain_id(int first, int count) {
  first = std::clamp(first, 0, 232);
  count = std::clamp(count, 1, 233 - first);
  const int start = static_cast<int>(::getpid() % count);
  std::error_code ec;
  const std::filesystem::path dir = std::filesystem::temp_directory_path(ec);
  if (ec) return first + start;
  for (int i = 0; i < count; ++i) {
    const int id = first + (start + i) % count;
    const std::string lock = (dir / ("vantage-dds-domain-" + std::to_string(id) + ".lock")).string();
    // Read-only is enough for flock, and opens another user's lock file too.
    const int fd = ::open(lock.c_str(), O_RDONLY | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return id;  // fd stays open: the lock lasts the process
    ::close(fd);
  }
  return first + start;
}

int test_domain_id() {
  if (const char* env = std::getenv("VANTAGE_DDS_DOMAIN"); env != nullptr && *env != '\0') return std::atoi(env);
  static const int id = reserve_domain_id(100, 130);
  return id;
}

}  // namespace vantage::dds

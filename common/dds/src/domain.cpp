#include "vantage/dds/domain.hpp"

#include <cstdlib>
#include <string>

#include <unistd.h>

namespace vantage::dds {

int test_domain_id() {
  if (const char* env = std::getenv("VANTAGE_DDS_DOMAIN"); env != nullptr && *env != '\0') return std::atoi(env);
  // Fast DDS derives UDP ports from the domain id (7400 + 250 * id + ...): ids above 232 overflow.
  return 100 + static_cast<int>(::getpid() % 130);
}

}  // namespace vantage::dds

#pragma once
// Domain ids for tests: unique per process so tests running in parallel never see each other.

namespace vantage::dds {

/// A domain id in 100..229 derived from the process id (or $VANTAGE_DDS_DOMAIN when set). A test
/// that spawns helper processes passes its id to them.
int test_domain_id();

}  // namespace vantage::dds

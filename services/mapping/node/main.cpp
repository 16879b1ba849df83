// vantage_mapping: the workspace map W (services/mapping/README.md). Integrates range images,
// publishes versioned deltas and durable snapshots, writes the map as OctoMap .bt on shutdown
// (and on SIGUSR1).
#include "service.hpp"

int main(int argc, char** argv) { return vantage::node::serve<vantage::mapping::node::Service>(argc, argv); }

// vantage_registration: the object model S (services/registration/README.md). Registers each range
// image against it, publishes RegisteredScan and ModelUpdate, writes <out>/model/ at shutdown and on
// SIGUSR1.
#include "service.hpp"

int main(int argc, char** argv) { return vantage::node::serve<vantage::registration::node::Service>(argc, argv); }

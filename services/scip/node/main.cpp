// vantage_scip: the hardware range sensor, a Hokuyo on SCIP 2.0 swept by joint 6 (services/scip/README.md).
#include "service.hpp"

int main(int argc, char** argv) { return vantage::node::serve<vantage::scip::node::Service>(argc, argv); }

// vantage_scip_emulator: a Hokuyo SCIP 2.0 device in software, over loopback TCP or a pty
// (services/scip/README.md). Simulation side: its lines are cast in the scene's ground truth.
#include "service.hpp"

int main(int argc, char** argv) { return vantage::node::serve<vantage::scip::emulator::Service>(argc, argv); }

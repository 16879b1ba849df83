// vantage_arm_sim: the simulated 6-DOF arm (services/arm_sim/README.md); also one move without DDS.
#include "service.hpp"

int main(int argc, char** argv) { return vantage::node::serve<vantage::arm_sim::node::Service>(argc, argv); }

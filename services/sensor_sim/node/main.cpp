// vantage_sensor_sim: the simulated range scanner (services/sensor_sim/README.md); also one scan
// to files without DDS.
#include "service.hpp"

int main(int argc, char** argv) { return vantage::node::serve<vantage::sensor_sim::node::Service>(argc, argv); }

// vantage_motion: SBIC-PRM motion planning over DDS (services/motion/README.md).
#include "service.hpp"

int main(int argc, char** argv) { return vantage::node::serve<vantage::motion_node::Service>(argc, argv); }

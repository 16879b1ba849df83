// vantage_nbv: the NBV service (services/nbv/README.md). Reads only the scene's SceneSetup.
#include "service.hpp"

int main(int argc, char** argv) { return vantage::node::serve<vantage::nbv_node::Service>(argc, argv); }

// vantage_coordinator: the paper's Algorithm 2 over DDS (services/coordinator/README.md). Drives the
// scanner, waits for mapping and registration, asks nbv for views and motion for paths, moves the
// arm, and saves the run record after every iteration.
#include "service.hpp"

int main(int argc, char** argv) { return vantage::node::serve<vantage::coordinator::Service>(argc, argv); }

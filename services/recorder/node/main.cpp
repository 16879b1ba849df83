// vantage_record: records every topic of a run's DDS domain, as it arrives, into one MCAP file
// (services/recorder/README.md).
#include "service.hpp"

int main(int argc, char** argv) { return vantage::node::serve<vantage::recorder::node::Service>(argc, argv); }

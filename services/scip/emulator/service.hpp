#pragma once
// vantage_scip_emulator as a process of the node runtime: its flags and the device it serves.
//   vantage_scip_emulator --scene bunny [--model urg-04lx|ust-10lx] [--port 10940 | --pty] [--domain N]
//   vantage_scip_emulator --scene bunny --fixed-joints-deg "0,-30,40,0,50,0" --port 0
//   vantage_scip_emulator --plane-m 0.8 --pty            (a wall ahead, no scene, no DDS)
// Faults: --bad-sum-every N --drop-every N --garbage-every N --disconnect-after N [--disconnect-times M] --mute
#include <string>
#include <string_view>

#include "vantage/node/runtime.hpp"
#include "vantage/scip/emulator.hpp"

namespace vantage::scip::emulator {

struct Service {
  static constexpr std::string_view kName = "scip_emulator";
  static constexpr std::string_view kAbout = "Vantage SCIP 2.0 device emulator (Hokuyo URG-04LX / UST-10LX), simulation side";
  static node::CommonHelp help();
  void add_flags(CLI::App& app);
  int run(const node::CommonOptions& common);

  ServeOptions serve = defaults();
  std::string model_name = "urg-04lx";  ///< --model
  std::string fixed_deg;                ///< --fixed-joints-deg: cast from these true joints, no arm_sim
  std::string endpoint_file;            ///< --endpoint-file: the address, for whoever started it
  int port = 10940;                     ///< --port (0: any free one)
  bool pty = false;                     ///< --pty instead of TCP
  bool no_noise = false;                ///< --no-noise
  double plane_m = 0.0;                 ///< --plane-m: no scene, a wall this far ahead

 private:
  static ServeOptions defaults();
};

}  // namespace vantage::scip::emulator

// articulad's configuration: a YAML file read with OpenCV's FileStorage
// (the format of the rig's calibration too; its first line must be
// %YAML:1.0). Every field is optional with the defaults below, unknown
// fields are refused by name, and command-line flags override the file.
// deploy/articulad.yaml is the documented default.
#pragma once

#include <string>
#include <vector>

#include "pipeline/core/status.h"

namespace articula::daemon {

struct Config {
  std::string rig_id = "virtual-rig";
  // The frame source. "sim": the virtual rig (pipeline/sim) at its 200 Hz
  // sensor rate, the head swaying and blinking; recorded sessions and the
  // V4L2 camera arrive with later steps of issue 4.
  std::string source = "sim";
  double sim_seconds = 0;        // 0: endless
  int sim_seed = 1;
  std::string codec = "ps3+2";
  std::string publish_endpoint = "tcp://127.0.0.1:5555";
  int publish_hwm = 8;           // messages queued per subscriber before ZeroMQ drops for it
  bool publish_texture = false;
  bool lossless = false;         // every group processed, the source waiting (replay only)
  double status_interval_s = 5;  // how often a status line goes to the log
};

// The file's fields over the defaults. Errors name the file and the field.
Expected<Config> ReadConfig(const std::string& path);
// Flags over a config: --source, --seconds, --seed, --codec, --publish,
// --hwm, --texture, --lossless, --rig-id. Errors name the flag.
Status ApplyFlags(const std::vector<std::string>& flags, Config* config);
// Checks the values. Errors name the field and what was expected.
Status Validate(const Config& config);

}  // namespace articula::daemon

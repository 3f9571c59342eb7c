// `articula register SESSION... [--reference SESSION:FRAME] -o OUT.mcap
// [--preview DIR]`: every 3D frame of every session registered to one
// reference face (pipeline/register/registration.h), written as the
// channels of docs/FORMATS.md "Registered sequences".
#pragma once

#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/io/session.h"
#include "pipeline/register/registration.h"

namespace articula::cli {

struct RegisterJob {
  std::vector<std::string> sessions;
  std::string reference_session;     // empty: the first session
  int64_t reference_frame = 0;       // its 3D frame index
  std::string output;                // .mcap
  std::string preview_dir;           // empty: no pictures
  int preview_every = 40;            // a picture every this many 3D frames (1 s at 40 Hz)
  reg::RegistrationOptions options;
  bool quiet = false;                // no progress lines
};

struct SessionRegistered {
  std::string session;
  uint64_t frames = 0, registered = 0, failed = 0, reacquired = 0;
  std::string first_failure;         // the first frame that failed, and why
};

struct RegisterSummary {
  std::vector<SessionRegistered> sessions;
  uint64_t registered = 0, failed = 0;
  size_t vertices = 0, vertices_in_crop = 0;
  double valid_vertex_fraction = 0;  // mean over registered frames
  reg::StepTimes mean_ms;            // per registered frame
  double wall_ms = 0;
};

Expected<RegisterSummary> RegisterSessions(const RegisterJob& job);

// "SESSION:FRAME" (the --reference of register and train) into the job.
Status ParseReference(const std::string& text, RegisterJob* job);

// One rig: the depth fields of every session lie on the same pinhole grid
// and the markers were painted on for it. The error names `path`.
Status SameRig(const std::string& path, const io::RigDescription& rig, const std::string& ref_path,
               const io::RigDescription& ref);

}  // namespace articula::cli

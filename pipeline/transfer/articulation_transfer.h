// A viseme space moved onto another person's neutral face mesh (its own
// topology, units and orientation): the paper's transfer of articulation,
// without an identity model.
//
// 1. The target in head coordinates (face_frame.h).
// 2. The source face fitted onto it (surface_fit.h), twice: first the space
//    at rest (silence's core: its nearest to a neutral face; the space's own
//    reference frame has the mouth a little open), then at the target's own
//    pose in the space (the first fit projected, with the space's prior:
//    coordinates shrunk towards its mean by pose_ridge).
// 3. Each target vertex takes the fitted source surface's point nearest to
//    it (a triangle, barycentric weights), and every component's
//    displacement there, turned by the similarity's rotation and **not
//    scaled**: articulation is carried in millimetres, so lips that meet on
//    the source meet on the target however large its face (a closure is a
//    contact, not a proportion). Across the lip line (lip_line.h: from the
//    source, placed by the target's texture where it has one) only the
//    target vertex's own side counts, so a target whose lips touch still
//    parts along its own line. The other target vertices are filled from
//    their neighbours (the source's holes: shadows, markers, the mouth's
//    slit), the mesh cut along the lip line, fading to no motion away from
//    the source's face (eyes, the back of the head, the inside of the mouth
//    are left alone).
// 4. The target's mesh is cut along its lip line (the vertices on it are
//    copied, one copy moving with each lip), so the mouth opens.
// 5. The result is a viseme space on the target's vertices: the same
//    coordinates, clusters and training frames, a mean and components of
//    its own (coordinates 0 at the space's mean), in the target's head
//    coordinates.
#pragma once

#include <string>
#include <vector>

#include "pipeline/core/mesh.h"
#include "pipeline/core/status.h"
#include "pipeline/model/viseme_space.h"
#include "pipeline/transfer/face_frame.h"
#include "pipeline/transfer/landmarks.h"
#include "pipeline/transfer/lip_line.h"
#include "pipeline/transfer/surface_fit.h"

namespace articula::transfer {

struct TransferOptions {
  FaceFrameOptions frame;
  SurfaceFitOptions fit;
  LipTextureOptions lip_texture;
  FaceLandmarks landmarks;       // given, in the target's own coordinates (landmarks.h); none: found
  LandmarkCheckOptions landmark_check;
  std::vector<std::string> neutral_phones = {"SIL"};  // the face at rest; /p b m/ when the space has none
  double reach_mm = 2;         // a target vertex this close to the fitted source takes its articulation
  bool estimate_pose = true;     // the face refitted at the target's own pose in the space
  double pose_ridge = 1000;      // the target's pose in the space: a standard deviation costs as much as this many mm^2 of fit
  bool mirror = true;          // unreached vertices take their mirror image's articulation
  bool cut_lips = true;        // the target's mesh cut along its lip line (copies of the vertices on it)
  double fill_screen = 0.002;  // the fill's fade: motion falls by e over ~1/sqrt(this) edges (36 mm at 1.6 mm)
  bool IsValid(std::string* error) const;
};

struct TransferResult {
  model::VisemeSpace space;        // on the target's vertices and then the lip cut's copies, head coordinates (mm)
  std::vector<uint32_t> copied_from;  // per copy (after the target's own vertices): the target vertex it copies
  FaceFrame frame;
  SurfaceFit fit;
  LipLine lip_line;                // where the target's mesh was cut
  FaceLandmarks landmarks;         // those used, in the target's own coordinates: given or found
  std::vector<float> reach;        // per target vertex: 1 articulated from the source .. 0 left alone (filled between)
  std::vector<bool> upper_lip;     // per target vertex: on the upper side of the lip line (where it matters)
  // Per target vertex (before the copies): the fitted source triangle its
  // articulation came from (the source's faces, three per triangle) and the
  // weights of its corners; -1 where it was filled. A mirrored vertex has
  // its mirror image's (mirrored true).
  std::vector<int32_t> source_triangle;
  std::vector<Eigen::Vector3f> source_weights;
  std::vector<bool> mirrored_from_other_side;
  std::vector<bool> not_face;      // per target vertex: on a surface apart from the face (eyeballs, teeth, ...), kept still
  Eigen::VectorXf neutral;         // the coordinates of the source face that was fitted (k)
  int articulated = 0;             // target vertices near the fitted source, or mirror images of such
  int mirrored = 0;                // of those, mirror images
};

// `name` names the target in errors and in the provenance.
Expected<TransferResult> TransferSpace(const model::VisemeSpace& source, const Mesh& target, const std::string& name,
                                       const TransferOptions& options = {});

}  // namespace articula::transfer

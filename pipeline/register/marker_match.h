// Painted markers matched across sessions: two marker constellations (3D
// points, mm, each in its own camera coordinates: a session's reference frame
// and another session's, or the first frame of a session whose reference
// frame is elsewhere) put in correspondence without knowing which marker is
// which, from the shape of the constellation alone.
//
// Method (RANSAC over triplets, deterministic: the reference triplets are
// drawn by a seeded generator): a well-shaped triplet of reference markers
// is looked up among the frame's markers by its three pairwise distances
// (a sorted table of the frame's pair distances finds the candidates for
// the first side, the distance matrix checks the other two); each
// candidate gives a rigid pose (Umeyama on three points), refitted once on
// the markers it explains; a pose scores the reference markers that land
// within tolerance_mm of a frame marker. The best pose is refined by
// AlignRigid on the mutually nearest pairs within tolerance_mm, reassigned
// and refitted until the assignment settles.
//
// Markers that moved with speech (lips, jaw) do not fit the rigid pose.
// They are matched in a second, looser pass only when the match is
// unambiguous and coherent: within nonrigid_radius_mm of where the pose
// puts the reference marker, each the other's nearest by a factor of
// distinct_ratio over any other unexplained marker on either side, and
// moved like its nearest matched or candidate neighbour (within
// coherence_mm; a jaw carries its markers together, a rigidly matched
// neighbour did not move, and a stray blob next to a missing marker moves
// like nothing around it). Otherwise
// they stay -1: a marker reported lost costs a little coverage, one
// silently matched to the wrong marker corrupts the registration. Loose
// matches are flagged and never enter the pose.
//
// The match must be clearly the only one: the best pose that assigns
// different markers (shares fewer than half of its rigid pairs with the
// best) must explain at most ambiguity_ratio of what the best explains.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "pipeline/core/status.h"
#include "pipeline/register/rigid_align.h"

namespace articula::reg {

struct MarkerMatchOptions {
  // Agreement of pairwise distances for candidate triplets, and the radius
  // within which a posed reference marker is the frame marker (mm). Marker
  // noise of 0.1-0.2 mm per coordinate on each side makes the difference
  // of two positions about 0.3 mm per coordinate, 0.9 mm at 99.9% in 3D;
  // markers sit 10 mm or more apart, so 1.5 mm is both safe and unambiguous.
  double tolerance_mm = 1.5;
  // Fewer markers explained rigidly than this: fail. A pose from three
  // markers always explains those three; on the virtual rig a random cloud
  // lets at most 4 be explained, a real match of the forehead, nose and
  // eyes 30 or so. (A wrong pose of the same face explained up to 9 over
  // 2000 simulated sessions: the ambiguity test weighs it against the best.)
  int min_matched = 8;
  // Reference triplets tried. A triplet leads to the right pose when its
  // three markers are all seen in the frame and rigid: with a third of the
  // markers non-rigid and some missing, about 1 in 6; 200 tries miss with
  // probability (5/6)^200 ~ 1e-16.
  int iterations = 200;
  uint32_t seed = 1;  // of the generator that draws the triplets
  // Triplets are well-shaped: every side and every altitude at least this
  // (mm), so 0.2 mm of noise tilts the pose by at most ~0.6 degrees.
  double min_triplet_side_mm = 20;
  // The best pose assigning different markers must explain at most this
  // fraction of the markers the best explains (measured on the virtual
  // rig: at most 9 against about 30, under 0.3).
  double ambiguity_ratio = 0.5;
  // The loose pass for markers that moved with speech (0 turns it off):
  // the search radius around the posed reference marker (mm: the chin at
  // 8 mm of jaw opening moves 7.4 mm; farther, the marker stays -1), the
  // factor by which the match must be nearer than any other candidate on
  // either side, how far (mm, in the reference) the nearest neighbour it is
  // compared with may be (lip markers sit 10 mm apart, the chin's 20 mm),
  // and by how much (mm) the two motions may differ (neighbouring lip
  // markers differ by about 1 mm at 8 mm of jaw opening; at 1.5 mm no
  // marker is mislabelled over 2000 simulated sessions with stray blobs 3 mm
  // from markers).
  double nonrigid_radius_mm = 8;
  double distinct_ratio = 2;
  double coherence_mm = 25;
  double coherence_tolerance_mm = 1.5;
  bool IsValid(std::string* error) const;
};

struct MarkerMatch {
  std::vector<int> frame_of_reference;  // per reference marker: index into `frame`, or -1 (not found)
  std::vector<int> reference_of_frame;  // per frame marker: index into `reference`, or -1 (spurious or unknown)
  std::vector<bool> rigid;              // per reference marker: matched within tolerance_mm of the pose
  RigidPose frame_from_reference;       // frame = R * reference + t, fitted on the rigid matches (AlignRigid)
  int matched = 0;                      // rigid and loose
  int rigid_matched = 0;
  double rms_mm = 0;                    // over the rigid matches
  int second_best = 0;                  // markers the best different pose explains (a lower bound
                                        // when below ambiguity_ratio of the best)
  int hypotheses = 0;                   // poses scored
};

// Matches two marker constellations (3D points, mm, each in its own camera
// coordinates) without known correspondence. Fails with a clear message
// naming the counts when no consistent match of at least min_matched
// markers exists (different faces, too few markers in view) or when two
// different matches explain the markers about equally well.
Expected<MarkerMatch> MatchMarkers(const std::vector<Eigen::Vector3d>& reference,
                                   const std::vector<Eigen::Vector3d>& frame, const MarkerMatchOptions& options);

}  // namespace articula::reg

// Teeth and tongue removal: inside a rectangle around the mouth, which the
// caller moves with the face (the lip markers' bounding box and a few mm),
// whatever lies behind the lips' inner edges (teeth, tongue, the dark cavity)
// is removed from the depth field, so that the hole filler (hole_fill.h)
// closes the mouth with a surface spanning the lips.
//
// Method. Seen by the camera the open mouth is a valley in depth between
// two ridges, the upper and the lower lip, and it is the only such valley
// in a column of the rectangle: above the upper lip and below the lower one
// the skin curves away (the nose and the chin, which would be ridges too,
// lie outside). So, column by column, a pixel is in the mouth when it lies
// more than `min_depth_behind_mm` behind both the frontmost pixel above it
// and the frontmost below it (fronts from a 3x3 median, so that one stray
// pixel is no front). Because the lips' inner edge is a step to the teeth,
// not a slope, the threshold holds however wide the mouth opens: a wider
// opening puts the tongue further back, not closer to the lips. Around
// that core, in turn:
//  - pieces smaller than min_piece_mm2 stay (noise on the lips, a few
//    misdecoded pixels of a marker);
//  - it grows into connected pixels behind the chord from the front above to
//    the front below by the parameter, and behind both by half of it: where
//    the lower lip recedes (the jaw carries it back), the teeth next to the
//    upper lip are behind it by the full step and behind the lower one by
//    less;
//  - pixels touching it that lie behind both fronts by half the parameter
//    (the pixels straddling the edge, with a depth between lip and tooth),
//    or off the 5x5 median of their neighbours by more than the parameter
//    (misdecoded, tens of mm off), go too, so that the fill starts from
//    clean lip edges.
// Invalid pixels take no part (the codec already rejects most of the dark
// cavity, albedo 0.06) and stay as they are. The texture is not used: a
// rule taking bright pixels would take the painted markers too, and the
// dark cavity is already invalid. On the virtual rig precision and recall
// are 97-100% wide and half open (tests/preprocess/mouth_interior_test.cc;
// docs/PERFORMANCE.md, "Tuning history").
// Connected components and morphology are OpenCV's.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "pipeline/core/depth_field.h"
#include "pipeline/core/status.h"

namespace articula::preprocess {

struct MouthInteriorOptions {
  // The one parameter: how far (mm, along the camera's z) a pixel must lie
  // behind the lips' front to count as mouth interior. The upper incisors,
  // the nearest of the interior, sit 5 mm behind the lips' inner edge on the
  // virtual rig's head (pipeline/sim/head_model.cc; on a real face more:
  // lips are 10-15 mm thick front to back); the lips are measured to
  // under 0.45 mm (1 sigma) at the rig's 500 mm. Half the step, 2.5 mm, is over
  // 5 sigma from both the lips and the teeth and splits the pixels
  // straddling the edge at its middle. The lower teeth and the tongue are
  // further back (the jaw carries them back as it opens), so one value holds
  // from slightly parted lips to a wide open mouth; anything from 1.5 to
  // 4 mm keeps a spoken sentence's precision and recall above 95%.
  double min_depth_behind_mm = 2.5;

  // A fixed constant, not for tuning: a connected piece of the core smaller
  // than this (mm^2 on the surface) is noise, not mouth. 1 mm^2 is 6 pixels
  // at the rig's 0.42 mm pitch: a 5-sigma noise outlier is one or two, a
  // real sliver of mouth interior (1 mm by several) is more
  // (docs/PERFORMANCE.md, "Tuning history").
  double min_piece_mm2 = 1.0;

  bool IsValid(std::string* error) const;  // names the field and what was expected
};

struct MouthInteriorResult {
  cv::Mat1b removed;      // the field's size: 255 where a pixel was removed (was valid, now not)
  int removed_pixels = 0;
};

// Removes the mouth interior (teeth, tongue, the dark cavity) inside `mouth`
// (pixel rectangle on the field's grid, clipped to it) from *depth: valid
// set to 0, points to NaN there. Pixels outside the rectangle are never
// changed; the lips themselves stay. Only pixels inside the rectangle are
// read, so it should hold the lips and little more (the nose's base or the
// chin's front inside it would be fronts too). A rectangle that lies off the field, or
// is under 3x3 pixels once clipped, is a no-op (Ok, nothing removed): a
// mouth out of view has nothing to remove. Errors (nothing changed):
// invalid options, a null field or result, a field whose valid mask does
// not match its points in size.
Status RemoveMouthInterior(const cv::Rect& mouth, const MouthInteriorOptions& options, DepthField* depth,
                           MouthInteriorResult* result);

}  // namespace articula::preprocess

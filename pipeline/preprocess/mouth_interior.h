// Teeth and tongue removal (issue 5, DESIGN.md roadmap step 3): inside a
// rectangle around the mouth, which the caller moves with the face (from the
// lip markers), whatever lies behind the lips' inner edges (teeth, tongue,
// the dark cavity) is removed from the depth field, so the hole filler
// (hole_fill.h) can close the mouth with a smooth surface spanning the lips.
//
// Method. The lips are the front of the mouth region: every point of the
// interior has, within a mouth's height of it, lip or skin in front of it.
// So the lips' front surface is the grey-scale opening of depth z (largest
// = furthest) by a flat square window as large as the rectangle's shorter
// side: at each pixel, the largest over all windows containing it of the
// frontmost z in the window. The opening reproduces z exactly wherever z is
// linear or convex within a window (the face's cheeks and chin curving
// away, the lips bulging forward) and cuts every valley narrower than the
// window, which is what the open mouth is in depth: a region deeper than its
// surroundings and narrower than the rectangle that encloses it. A pixel is
// removed when it lies more than `min_depth_behind_mm` behind that front
// surface. The lip edge is a step (lip to teeth several mm), so the
// threshold does not depend on how wide the mouth opens, which is why one
// value holds over a whole session: opening the mouth wider moves the
// tongue further back, not closer to the lips.
// Then come two clean-ups, each with a fixed constant that does not need
// tuning (see MouthInteriorOptions): pieces of the removal too small to be
// part of a mouth (isolated noisy pixels on the lips) are kept; valid pixels
// much darker than the lips that touch the removal (the cavity, where the
// codec's weak signal makes the depth unreliable: albedo 0.06 against the
// lips' ~0.4) are removed with it.
// Invalid pixels are ignored throughout (in the opening they take part in no
// window's minimum), and are left as they are.
// Morphology and connected components are OpenCV's.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "pipeline/core/depth_field.h"
#include "pipeline/core/status.h"

namespace articula::preprocess {

struct MouthInteriorOptions {
  // The one parameter: how far (mm, along the camera's z) a pixel must lie
  // behind the lips' front surface to count as mouth interior. The upper
  // incisors, the nearest of the interior, sit 5 mm behind the lips' inner
  // edge on the virtual rig's head (pipeline/sim/head_model.cc; on a real
  // face they are further back still: the lips are 10-15 mm thick); the lip
  // surface itself is measured to ~0.45 mm (1 sigma) at the rig's 500 mm. Half
  // the step, 2.5 mm, is over 5 sigma from the lips and over 5 sigma from
  // the teeth, and splits the pixels straddling the edge at its middle. The
  // lower teeth and the tongue are further back (the jaw carries them back
  // as it opens), so the value holds from a slightly parted mouth to a wide
  // open one.
  double min_depth_behind_mm = 2.5;

  // Fixed constants, not for tuning:
  // A connected piece of the removal smaller than this (mm^2, on the lips'
  // surface) is noise, not mouth: a 1 mm x 2 mm sliver of the interior is
  // already 12 pixels at the rig's 0.42 mm per pixel; a 5-sigma noise
  // outlier is one or two.
  double min_piece_mm2 = 1.0;
  // Valid pixels touching the removal whose texture is below this fraction
  // of the rectangle's median (the lips' and skin's grey level) are cavity:
  // its albedo is 0.06 against the lips' 0.42, a seventh; teeth (0.8) and
  // tongue (0.45) are not darker than the lips, so this never reaches them.
  double dark_fraction = 0.35;

  bool IsValid(std::string* error) const;  // names the field and what was expected
};

struct MouthInteriorResult {
  cv::Mat1b removed;      // the field's size: 255 where a pixel was removed (was valid, now not)
  int removed_pixels = 0;
};

// Removes the mouth interior (teeth, tongue, the dark cavity) inside `mouth`
// (pixel rectangle on the field's grid, clipped to it) from *depth: valid
// set to 0, points to NaN there. Pixels outside the rectangle are never
// changed (those around it are read, as context for the lips' surface). The
// lips themselves stay. A rectangle that lies off the field, or is empty once
// clipped, or is smaller than 3x3 pixels, is a no-op (Ok, nothing removed): a
// mouth out of view has nothing to remove. Errors: invalid options, a null
// field or result, a field whose valid mask or texture (when present) does
// not match its points in size.
Status RemoveMouthInterior(const cv::Rect& mouth, const MouthInteriorOptions& options, DepthField* depth,
                           MouthInteriorResult* result);

}  // namespace articula::preprocess

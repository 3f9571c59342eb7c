// The painted markers: found in a reference frame's grey texture as small
// bright blobs, followed frame to frame by template matching (10x10 templates
// searched in 20x20 windows by squared difference, OpenCV's matchTemplate,
// refined to sub-pixel by a parabola through the minimum and its neighbours),
// and placed in 3D on the depth field. A marker the search cannot place
// confidently (the best match poor, on the window's edge, or on no valid
// surface) is reported lost, never silently placed elsewhere.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "pipeline/core/depth_field.h"
#include "pipeline/core/status.h"

namespace articula::reg {

struct MarkerDetectOptions {
  // A marker is brighter than the skin around it by at least this (grey
  // levels, after a white top-hat over tophat_px), covers min..max_area_px
  // pixels (the rig's 3 mm markers: about 40 at 0.4 mm per pixel) and fills
  // at least min_fill of its bounding box (round, not a streak).
  double min_contrast = 25;
  int tophat_px = 15;
  int min_area_px = 8, max_area_px = 200;
  double min_fill = 0.45;
  bool IsValid(std::string* error) const;
};

struct Marker2D {
  cv::Point2d pixel;     // the intensity-weighted centre, on the field's pixel grid
  double contrast = 0;   // its brightness over the background, grey levels
  int area = 0;
};

// Markers on the valid surface of `depth` (its texture), brightest first.
Expected<std::vector<Marker2D>> DetectMarkers(const DepthField& depth, const MarkerDetectOptions& options);

struct MarkerTrackOptions {
  int template_px = 10;
  int search_px = 20;
  // The best match's mean squared difference must be below this (grey
  // levels squared): 30 levels RMS. Noise and shading changes stay well
  // under it; another feature or an occlusion does not.
  double max_mean_sqdiff = 900;
  // And below this fraction of the template's own variance (0: not
  // checked): plain skin next to a faint marker can match under
  // max_mean_sqdiff, but costs about the template's variance.
  double max_sqdiff_to_variance = 0;
  // A match whose window in the next frame is more than this fraction
  // invalid (with next_valid) is lost: a shadow edge across it changes its
  // look, and the match drifts.
  double max_invalid_fraction = 0.1;
  bool IsValid(std::string* error) const;
};

struct TrackedMarker {
  cv::Point2d pixel;
  bool found = false;
  double mean_sqdiff = 0;
};

// Where each marker of `previous` (at its pixel) is in `next`, both grey
// textures of one size. A marker whose previous entry was not found stays
// lost. With `next_valid` (the next depth field's mask), a marker whose
// template window there is more than max_invalid_fraction invalid is lost
// too.
std::vector<TrackedMarker> TrackMarkers(const cv::Mat1b& previous, const std::vector<TrackedMarker>& markers,
                                        const cv::Mat1b& next, const MarkerTrackOptions& options,
                                        const cv::Mat1b* next_valid = nullptr);

// The same with fixed templates: each marker's template cut from `source`
// (a reference frame's texture) at source_pixels[i] and searched for in
// `next` around predicted[i] (where the marker should be: its place in the
// previous frame, or the pose's projection of a marker lost there; NaN:
// not searched). Templates from one frame do not drift as templates taken
// from each previous match do (their errors add up frame after frame).
// With `source_mask` (8-bit, the source's size) a template is compared
// only where the mask is non-zero (the mean squared difference over those
// pixels; a template with none is lost). An exact match (no difference)
// takes no sub-pixel shift, so a marker searched for in its own frame at
// its own place is found exactly there.
std::vector<TrackedMarker> TrackMarkersFrom(const cv::Mat1b& source, const std::vector<cv::Point2d>& source_pixels,
                                            const cv::Mat1b& next, const std::vector<cv::Point2d>& predicted,
                                            const MarkerTrackOptions& options, const cv::Mat1b* next_valid = nullptr,
                                            const cv::Mat1b* source_mask = nullptr);

// The marker's 3D point: the depth field's points bilinearly interpolated at
// the pixel; false when any of the four neighbours is not valid.
bool MarkerPoint(const DepthField& depth, const cv::Point2d& pixel, Eigen::Vector3d* point);

// The same, less noisy: a plane fitted (least squares, per coordinate, over
// pixel offsets) to the valid points within `radius` pixels that lie within
// 3 mm of the bilinear point, evaluated at the pixel. Over a 7x7 window
// (3 mm) a face departs from its tangent plane by hundredths of a mm while
// the depth noise of one pixel (~0.2 mm) is averaged over ~49. With under
// 60% of the window usable, the bilinear point.
bool MarkerPointFitted(const DepthField& depth, const cv::Point2d& pixel, int radius, Eigen::Vector3d* point);

}  // namespace articula::reg

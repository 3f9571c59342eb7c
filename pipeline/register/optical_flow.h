// Dense correspondence between a frame and the reference face:
// coarse-to-fine optical flow on the two-channel cylindrical map (channel 0
// the radius from the head's vertical axis, weighted into
// grey-level-comparable units; channel 1 the grey texture), giving for
// every reference cell where it is in the frame.
//
// Method. A Gaussian pyramid of both images (cv::pyrDown; validity carried
// along as a weight, so invalid cells neither darken nor pull in the levels
// above). At each level, coarsest first, a few iterations of windowed
// Lucas-Kanade on both channels jointly: the frame is sampled bilinearly at
// each cell's current flow, and each cell's flow becomes the least-squares
// minimum over its window_px x window_px window of the linearised residual
// of both channels, with the reference's gradients (inverse-compositional in
// spirit: the gradients and their products are computed once per level, not
// per iteration). Cells invalid in the reference, and cells whose sample
// touches an invalid frame cell, contribute nothing to the window sums. The
// flow found at one level, as a correction to the starting flow, is
// upsampled (cv::pyrUp, x2) to start the next.
// The sampling and the window sums are written here rather than taken from
// cv::remap and cv::boxFilter: sampling fused with the per-cell terms reads
// the frame once and writes the five planes the sums need, and the sums of
// all five run row by row in float. Each of those two OpenCV calls alone
// takes most of what a whole iteration here does (docs/PERFORMANCE.md).
//
// Why: the motion after rigid alignment is smooth speech deformation up to
// 20-30 cells at the jaw, far beyond the linearisation's reach (about a
// quarter of the skin texture's 6-cell period at full resolution, which
// aliases beyond half of it); four halvings bring 30 cells to under 2, where
// the radius channel and the large features (eyebrows, markers, lips' edges)
// still carry contrast, and each finer level refines by under a cell. Two
// channels because neither suffices alone: the lips have no texture but have
// shape; the cheeks have little shape but have skin texture. A 5x5 window is
// the smallest that spans most of one texture period and keeps the flow's
// resolution near the lips' scale.
//
// Low contrast. Where the window's 2x2 structure tensor has its smaller
// eigenvalue below min_eigen (uniform lips, the aperture problem along a
// plain slope, invalid cells) the solve is noise, so it is not used: those
// cells take their flow by relaxation, repeated normalised averaging over
// the window weighted by confidence (confident cells weight 1 and keep their
// solved flow; the others are relaxed towards their neighbours, so flow
// diffuses in from the confident boundary, as a membrane). At coarse levels a
// lip is a few cells wide and fills in a few passes; finer levels start from
// that and only refine near the boundary.
//
// Warm start. Frames come in order at 40 Hz, so the previous frame's flow is
// within a few cells of this one's. With `initial`, the pyramid computes a
// correction to it from warm_levels levels (fewer than a cold start: the
// frame-to-frame change is small), keeping the initial flow's fine detail.
//
// Cost. The finest level costs three times all the coarser ones together,
// so it gets fewer iterations and relaxation passes (finest_*): it starts
// within a fraction of a cell of its answer, and the large low-contrast
// areas were already filled above. A 320x400 pair takes about 8 ms of CPU
// time on one thread, and 1.6x less on two (bench/bench_register.cc,
// BM_Flow; docs/PERFORMANCE.md).
//
// No library flow fits: OpenCV's calcOpticalFlowPyrLK is sparse, and its
// dense flows (Farneback, DIS; the video module, not linked here) take one
// 8-bit channel and no validity mask.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "pipeline/core/status.h"

namespace articula::reg {

struct FlowOptions {
  // Pyramid levels, the full resolution included: 5 is four halvings, 30
  // cells at the jaw become 1.9 at the coarsest.
  int levels = 5;
  // Levels used when warm-started: 3 (two halvings) takes a frame-to-frame
  // change of up to about 6 cells (3 mm in 25 ms: 120 mm/s, fast lips)
  // down to 1.5 cells at its coarsest level.
  int warm_levels = 3;
  int window_px = 5;  // the windowed cost's window (odd)
  // Iterations (sample, solve, update) per level, and at the finest level:
  // that one starts within a fraction of a cell (the level above converged
  // at half the resolution), where the linearisation is good; in the tests
  // two iterations there do what four do, to 0.001 cells.
  int iterations = 4;
  int finest_iterations = 2;
  // A cell is "low contrast" when its window's structure tensor (summed over
  // both channels), divided by the window's cell count, has its smaller
  // eigenvalue below this, in (grey levels per cell)^2 at full resolution
  // (a quarter of it a level coarser: pyrDown averages the noise away).
  // 4 is an RMS gradient of 2 grey levels per cell in the weakest direction,
  // about twice what noise of 2 grey levels alone gives (Scharr's gradient,
  // divided by 32, keeps 0.23 of the noise's variance: 2 channels x 0.23 x 4
  // = 1.8). The skin's albedo texture is far above it, the lips below.
  double min_eigen = 4;
  // Relaxation passes after each level's iterations (each carries flow
  // window_px / 2 cells further into low-contrast areas, for about 5 % of
  // the flow's time), and after the finest level's, where they only need to
  // sharpen the coarser levels' fill at its edges (docs/PERFORMANCE.md,
  // "Tuning history").
  int relax_iterations = 6;
  int finest_relax_iterations = 4;
  // The weight of low-contrast cells in the relaxation's averages (confident
  // ones weigh 1): below 1, their flow comes mostly from the confident
  // boundary, not from each other's earlier guesses.
  double relax_low_weight = 0.2;
  // How strongly a low-contrast cell holds on to the flow it came into the
  // level's relaxation with (from the coarser levels and the initial flow),
  // as a weight beside its window's (a confident cell weighs 1): 0 lets
  // the window's average replace it entirely.
  double relax_anchor = 0;
  // The largest update of one iteration, in cells at the level's scale: the
  // linearisation is no good beyond it; a bigger step is clamped.
  double max_step_px = 1;
  bool IsValid(std::string* error) const;  // names the field and what was expected
};

struct FlowResult {
  cv::Mat2f flow;        // per reference cell (x, y) in cells: the frame's matching point is cell + flow
  cv::Mat1b confident;   // 255 where the windowed cost determined the flow (not relaxation)
  int confident_cells = 0;
};

// Flow from `reference` to `frame` (both CV_32FC2, same size; channel 0 the
// weighted radius, channel 1 the grey texture) with validity masks (8-bit,
// non-zero valid, same size); `initial` (optional, same size, CV_32FC2)
// warm-starts it. Cells invalid in the reference get flow by relaxation only.
Status ComputeFlow(const cv::Mat2f& reference, const cv::Mat1b& reference_valid, const cv::Mat2f& frame,
                   const cv::Mat1b& frame_valid, const cv::Mat2f* initial, const FlowOptions& options,
                   FlowResult* result);

}  // namespace articula::reg

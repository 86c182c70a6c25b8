// What the photo's noise and its response curve do to each object's
// reflectance, predicted from the photo itself (failing clearly: "make it fail
// clearly there, never silently wrong"; docs/stability.md).
//
// Noise. A pixel's linear value is g(v) for its code v, and g (sRGB, a
// gamma) is curved: E[g(v + n)] differs from g(v), so zero-mean noise on the
// codes moves an object's mean linear value, and its rd with it, before any
// model sees it. Codes also clip at 0, and pixels at the saturation code are
// dropped, which moves the mean of those kept further. The prediction: the
// object's clean codes estimated by a local mean of its codes (a smooth
// surface's shading varies slowly; the noise left in a 7 x 7 mean is a
// seventh), the noise sigma measured on its neighbouring pixels' differences,
// and each clean code put through the noise in expectation (clipped,
// rounded, dropped at saturation): the kept mean of g against the clean mean.
//
// Response curve. The tags' white and black cells (PaperCheck) see the same
// light, so photo / (albedo x S) is the same on both when the linear values
// are linear in radiance. The black cells' ratio r to the white, divided by
// what the noise alone predicts for it, measures how far the chain is from
// linear at the black paper's level: a relative error |r - 1|. One pair of
// grey levels cannot tell the shape of the curve's error, so every object is
// taken to be as far off, relative to the white paper, as the black paper
// is: an rd error of |r - 1| x rd. Measured on declared gammas 1.6-3.0 for
// an sRGB photo, that bounds every object's error but one (docs/stability.md).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/inverse/inverse.h"
#include "core/io/image.h"
#include "core/io/image_io.h"
#include "core/io/response.h"
#include "core/render/index_map.h"

namespace lumiere {

// One set of pixels: an object's usable pixels, or one kind of paper cell.
struct CodeStatistics {
  size_t pixels = 0;
  double sigma = 0;                                       // noise, normalised code units (1 = full scale)
  Eigen::Vector3d mean_linear = Eigen::Vector3d::Zero();  // mean g(v) - black level, per channel
  Eigen::Vector3d noise_bias = Eigen::Vector3d::Zero();   // predicted relative bias of that mean
  // The relative change of the least-squares mean (as noise_bias weighs it)
  // per unit shift of every clean code (normalised units): sum |g| g' / sum g^2.
  Eigen::Vector3d code_slope = Eigen::Vector3d::Zero();
};

struct NoiseBias {
  // An integer-coded frame: float frames have no codes to clip or curve, and
  // keep noise_bias 0 (pixels and mean_linear are measured on any frame).
  bool measured = false;
  double sigma = 0;  // the whole photo's noise, normalised code units
  int bits = 8;
  std::vector<CodeStatistics> objects;  // by object index (index value - 1)
  CodeStatistics white, black;          // the tags' paper cells (pixels 0 without paper)
};

// Pairs of horizontal neighbours a set needs for its own sigma; with fewer
// it takes the whole photo's.
inline constexpr size_t kMinNoisePairs = 64;

// The clean-code window's half side (7 x 7).
inline constexpr int kCleanWindow = 3;

// `values`: the frame as read (normalised codes, before the response);
// `usable`: per pixel, the usable-pixel mask (saturated pixels included);
// `saturated`: per pixel; `paper`: the tags' paper pixels with their
// albedos (may be empty). Objects are the index map's values 1..objects.
NoiseBias MeasureNoiseBias(const Image& values, const ImageHeader& header, const Response& response,
                           double black_level, const IndexMap& map, const std::vector<uint8_t>& usable,
                           const std::vector<uint8_t>& saturated, size_t objects,
                           const PhotometricReference& paper);

// The noise's predicted rd error on an object of reflectance `rd`: the RMS
// over channels of rd_c x bias_c (the rd goal is an RMS). The light the
// object receives from surfaces whose rds the same noise moved is left out:
// it cancels part of the bias on a surface lit mostly indirectly (measured:
// docs/stability.md), so this errs on the side of flagging.
double NoiseRdError(const CodeStatistics& s, const Eigen::Vector3d& rd);

// What a JPEG's quantisation can do to an object's mean, whatever the
// blocks hold: a block's mean code is kept to within half its DC step
// (step / 16 codes, core/io/image_io.h JpegCoding), the luma's and each
// chroma's, and on a surface of one colour the chroma's rounding is the same
// in every block, so it does not average out. Through the JFIF conversion to
// RGB (R = Y + 1.402 Cr, G = Y - 0.344 Cb - 0.714 Cr, B = Y + 1.772 Cb),
// each channel's code is kept to within the sum of those halves (an RGB
// JPEG: its own half; a grey one: the luma's), and the object's
// least-squares mean to within code_slope times that. A bound to first
// order, not an estimate: what the decoder's rounding and clamping of each
// pixel add is left out. Its rd error is the RMS over channels of rd_c x
// that bound. CMYK and YCCK JPEGs: NaN, not derived. 8-bit codes.
Eigen::Vector3d CodingCodeBound(const JpegCoding& coding);
double CodingRdError(const CodeStatistics& s, const JpegCoding& coding, const Eigen::Vector3d& rd);

// The chain's error the paper shows, after the noise's part.
struct CurveCheck {
  bool measured = false;
  double noise_ratio = 1;     // the black-to-white ratio the noise alone predicts
  double relative_error = 0;  // |ratio / noise_ratio - 1|, less two of the ratio's standard errors
};
CurveCheck CheckCurve(const PaperCheck& paper, const NoiseBias& noise);

// Its rd error on an object: relative_error x the RMS of rd over channels.
double CurveRdError(const CurveCheck& curve, const Eigen::Vector3d& rd);

}  // namespace lumiere

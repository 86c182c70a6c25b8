// The recovery pipeline's stages and the typed results they hand on
// (pipeline/recover.cpp runs them; pipeline/materials_json.cpp serialises
// them as materials.json). Internal to pipeline/.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "calib/register_bundle.h"
#include "core/checks/edge_alignment.h"
#include "core/checks/radiometric_check.h"
#include "core/checks/unobserved_light.h"
#include "core/inverse/inverse.h"
#include "core/inverse/ladder.h"
#include "core/io/bundle.h"
#include "core/io/image_io.h"
#include "core/render/budget.h"
#include "pipeline/recover.h"
#include "report/report.h"

namespace lumiere {

// The photo as measured, and what it says before any model.
struct PhotoStage {
  size_t frame = 0;             // the frame whose radiance is measured
  bool merged = false;          // an exposure bracket merged into one radiance image
  nlohmann::json bracket_used;  // the merge's description (null: one frame)
  RadianceImage photo;
  ImageHeader header;  // the frame's, as read (not for a merged bracket)
  // Per pixel, 1 where the photo is or may be clipped: saturated, or in a
  // JPEG's coding block that holds a saturated pixel (ClippedBlocks).
  std::vector<uint8_t> clipped;
  PhotometricReference tag_paper;      // the tags' paper seen unclipped
  PhotometricReference checked_paper;  // what the paper's checks measure (a JPEG's whole blocks)
  PhotometricReference reference;      // what fixes the scale without exposure_scale
  NoiseBias noise;                     // the photo's noise through its response (not for a merged bracket)
  std::optional<JpegCoding> coding;    // a JPEG frame's quantisation (core/io/image_io.h)
  EdgeAlignment edges;                 // the photo's edges against the model's
  bool edges_off = false;              // further off than the usable mask's margin

  // A JPEG frame (not a merged bracket): coded in blocks, whose errors stay
  // inside them (core/checks/usable_mask.h).
  bool CodedInBlocks() const { return !merged && header.format == "jpeg"; }

  // Normalised code units to codes (0 for float frames).
  double Codes(double sigma) const {
    return noise.measured && noise.bits > 0 && noise.bits < 31 ? sigma * double((1u << noise.bits) - 1) : 0.0;
  }
};

// `--budget`'s plan for the forward model, and its part of materials.json
// (null without a budget).
struct BudgetStage {
  std::optional<BudgetPlan> plan;
  nlohmann::json json = nullptr;
};

// What checks each object's verdict after recovery (docs/stability.md).
struct RecoveryChecks {
  PaperCheck paper;          // the tags' paper as a test of the radiometric chain
  bool paper_wrong = false;  // its rd error over the goal
  std::string paper_why;     // the reason given when it is
  CurveCheck chain;          // the chain's error beyond what the noise explains
  UnobservedSensitivity unobserved;
  std::vector<size_t> clipped_above;  // per object: saturated pixels a diffuse rung cannot explain
  // Per object: its saturated pixels (as above) whose mirror direction sees
  // an emitter, where the diffuse prediction is under kClippedHighlight of
  // the clipped value (a lamp's reflection; one is enough to flag it).
  std::vector<size_t> clipped_highlight;
};

// The diffuse prediction's largest share of a saturated pixel's value where
// a clipped pixel that mirrors a lamp counts as a highlight. Chosen on the
// randomised family's 40 tuning rooms: on their diffuse objects the diffuse
// prediction at such pixels is never under 0.71 of the clipped value (the
// near-field light of a lamp on a wall), on the glossy ones left diffuse it
// is 0.12-0.67 (docs/ladder.md, "Highlights clipped in every frame").
constexpr double kClippedHighlight = 0.5;

// Everything materials.json is written from.
struct RecoverState {
  const RecoverRequest& settings;  // as applied (after the budget's plan)
  const Bundle& bundle;
  const BundleRegistration& reg;
  const PhotoStage& photo;
  const BudgetStage& budget;
  const Recovery& result;
  const RecoveryChecks& checks;
  size_t jpeg_dropped = 0;
  const std::vector<ReportStage>& stages;
};

// materials.json's objects (name -> entry), with the textured objects' maps
// to write and each fitted object's error per pass for the report.
struct ObjectsJson {
  nlohmann::json objects = nlohmann::json::object();
  std::vector<ObjectVerdict> verdicts;
  // A textured object's map: its files are maps/STEM_rd.exr and .png, STEM
  // the object's name made a safe, unique file name (SafeFileName).
  struct Textured {
    std::string name, stem;
    std::shared_ptr<const TextureMap> map;
  };
  std::vector<Textured> textured;
  std::set<std::string> stems;  // the stems taken
  std::vector<std::pair<std::string, std::vector<double>>> histories;
};
ObjectsJson MaterialsObjects(const RecoverState& state);

// The whole materials.json (docs/bundle_format.md's material output).
nlohmann::json MaterialsDocument(const RecoverState& state, const nlohmann::json& objects);

}  // namespace lumiere

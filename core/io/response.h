// Camera responses: the map from a normalised pixel value v in [0, 1] (a code
// c of a B-bit image is v = c / (2^B - 1); EXR values are used as they are) to
// a value linear in scene radiance (docs/bundle_format.md, frames.json).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/base/json_field.h"

namespace lumiere {

class Response {
 public:
  virtual ~Response() = default;
  // v -> linear value, for channel 0 (R), 1 (G) or 2 (B).
  virtual double ToLinear(double v, int channel) const = 0;
  // True when v is at or past the code where the sensor saturates.
  virtual bool Saturated(double v) const { return v >= 1.0; }
  // The lowest normalised code that is saturated.
  virtual double SaturationLevel() const { return 1.0; }
  // The bit depth a table response is defined for; 0 for analytic curves.
  virtual int Bits() const { return 0; }
  // As written in frames.json ("srgb", "gamma:2.2", "linear", or the file).
  virtual std::string Name() const = 0;
};

class LinearResponse final : public Response {
 public:
  double ToLinear(double v, int) const override { return v; }
  std::string Name() const override { return "linear"; }
};

// IEC 61966-2-1: v <= 0.04045 ? v / 12.92 : ((v + 0.055) / 1.055)^2.4.
class SrgbResponse final : public Response {
 public:
  double ToLinear(double v, int) const override;
  std::string Name() const override { return "srgb"; }
};

// v^G.
class GammaResponse final : public Response {
 public:
  explicit GammaResponse(double gamma) : gamma_(gamma) {}
  double ToLinear(double v, int) const override;
  std::string Name() const override;
  double gamma() const { return gamma_; }

 private:
  double gamma_;
};

// A measured table: {"bits": B, "channels": [[2^B values] x 3],
// "saturation_code": C}, monotonic (non-decreasing) per channel.
class TableResponse final : public Response {
 public:
  // Validates `json` (from file `name`); errors name the field.
  TableResponse(const JsonField& json, std::string name);
  double ToLinear(double v, int channel) const override;
  bool Saturated(double v) const override;
  double SaturationLevel() const override { return saturation_code_ / double((1 << bits_) - 1); }
  int Bits() const override { return bits_; }
  std::string Name() const override { return name_; }
  int saturation_code() const { return saturation_code_; }

 private:
  int Code(double v) const;
  std::string name_;
  int bits_ = 8;
  int saturation_code_ = 255;
  std::array<std::vector<double>, 3> table_;
};

// "linear", "srgb" or "gamma:G"; nullptr for anything else (a response file).
std::unique_ptr<Response> MakeAnalyticResponse(const std::string& spec);

}  // namespace lumiere

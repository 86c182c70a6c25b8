#include "core/io/response.h"

#include <charconv>
#include <cmath>

#include "core/base/error.h"

namespace lumiere {

double SrgbResponse::ToLinear(double v, int) const {
  return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

double GammaResponse::ToLinear(double v, int) const { return v <= 0 ? 0.0 : std::pow(v, gamma_); }

std::string GammaResponse::Name() const {
  char buffer[64];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, gamma_);
  return "gamma:" + std::string(buffer, ec == std::errc() ? end : buffer);
}

TableResponse::TableResponse(const JsonField& json, std::string name) : name_(std::move(name)) {
  json.ExpectObject();
  const JsonField bits = json["bits"];
  bits_ = bits.Integer();
  if (bits_ < 1 || bits_ > 16) bits.Fail("a bit depth from 1 to 16");
  const size_t codes = size_t(1) << bits_;
  const JsonField channels = json["channels"];
  if (channels.ArraySize() != 3) channels.Fail("3 tables (R, G, B)");
  for (int c = 0; c < 3; ++c) {
    const JsonField table = channels[c];
    if (table.ArraySize() != codes) table.Fail("an array of " + std::to_string(codes) + " values (2^bits)");
    table_[c].resize(codes);
    for (size_t i = 0; i < codes; ++i) {
      table_[c][i] = table[i].Number();
      if (i > 0 && table_[c][i] < table_[c][i - 1])
        table[i].Error("the table must be monotonic (non-decreasing), but code " + std::to_string(i) +
                       " maps below code " + std::to_string(i - 1));
    }
  }
  saturation_code_ = int(codes) - 1;
  if (auto sat = json.Optional("saturation_code")) {
    saturation_code_ = sat->Integer();
    if (saturation_code_ < 0 || saturation_code_ >= int(codes))
      sat->Fail("a code from 0 to " + std::to_string(codes - 1));
  }
}

int TableResponse::Code(double v) const {
  const double max_code = double((1 << bits_) - 1);
  const double code = std::round(std::clamp(v, 0.0, 1.0) * max_code);
  return int(code);
}

double TableResponse::ToLinear(double v, int channel) const { return table_[channel][Code(v)]; }

bool TableResponse::Saturated(double v) const { return Code(v) >= saturation_code_; }

std::unique_ptr<Response> MakeAnalyticResponse(const std::string& spec) {
  if (spec == "linear") return std::make_unique<LinearResponse>();
  if (spec == "srgb") return std::make_unique<SrgbResponse>();
  if (spec.rfind("gamma:", 0) == 0) {
    const std::string g = spec.substr(6);
    double gamma = 0;
    auto [end, ec] = std::from_chars(g.data(), g.data() + g.size(), gamma);
    if (ec != std::errc() || end != g.data() + g.size() || !(gamma > 0) || !std::isfinite(gamma))
      throw std::invalid_argument("'gamma:G' needs a positive number G, got '" + g + "'");
    return std::make_unique<GammaResponse>(gamma);
  }
  return nullptr;
}

}  // namespace lumiere

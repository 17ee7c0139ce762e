// libFuzzer target: job parameters from raw bytes, as the server and the CLI take them
// (nlohmann::json::parse, then params_from_json). Bytes that are not JSON fail with
// json::exception only (parse_error, or out_of_range for "1e999"); JSON that is not valid
// parameters fails with ParamError naming a key that could be shown and sent back in a JSON reply.
// Accepted parameters must survive their own round trip: params_to_json's output parses back to the
// same parameters.

#include <cmath>
#include <cstdint>
#include <exception>
#include <string_view>

#include <nlohmann/json.hpp>

#include "engine/base/errors.h"
#include "engine/pipeline/params.h"
#include "fuzz_check.h"

namespace countershade::fuzz {
namespace {

using nlohmann::json;

bool near(const json& a, const json& b) {
  if (a.is_number() && b.is_number()) {
    const double x = a.get<double>(), y = b.get<double>();
    return x == y || std::abs(x - y) <= 1e-6 * std::max(std::abs(x), std::abs(y));
  }
  if (a.type() != b.type() || a.size() != b.size()) return false;
  if (a.is_object()) {
    for (const auto& [key, value] : a.items()) {
      if (!b.contains(key) || !near(value, b[key])) return false;
    }
    return true;
  }
  if (a.is_array()) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!near(a[i], b[i])) return false;
    }
    return true;
  }
  return a == b;
}

void check_accepted(const Params& params) {
  const json applied = params_to_json(params);
  Params again;
  try {
    again = params_from_json(json::parse(applied.dump()));
  } catch (const std::exception& e) {
    finding("params_to_json wrote parameters params_from_json refuses", e.what());
  }
  check(near(applied, params_to_json(again)), "parameters changed in a round trip",
        applied.dump() + "\n  " + params_to_json(again).dump());
  // What the engine is then given must be in range.
  const SizeRequest size = params.size_request();
  check(!size.height_mm || (*size.height_mm > 0 && std::isfinite(*size.height_mm)),
        "height_mm accepted but not positive and finite");
  check(!size.scale || (*size.scale > 0 && std::isfinite(*size.scale)),
        "scale accepted but not positive and finite");
  const AoOptions ao = params.ao_options();
  check(ao.rays >= 16 && ao.rays <= 65536, "rays accepted outside [16, 65536]");
  check(is_finite(ao.lighting.direction) && std::abs(norm(ao.lighting.direction) - 1.0f) < 1e-3f,
        "lighting direction accepted but not a unit vector");
  check(params.scattering.radius_mm >= 0 && params.scattering.radius_mm <= 50,
        "scattering radius accepted outside [0, 50] mm");
}

}  // namespace
}  // namespace countershade::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace countershade;
  using namespace countershade::fuzz;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  nlohmann::json parsed;
  try {
    parsed = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    // parse_error, and out_of_range 406 for numbers beyond double's range ("1e999"): callers
    // must catch json::exception, not only parse_error. The message is nlohmann's and quotes
    // the input raw, invalid UTF-8 included: the server must clean it before a JSON reply.
    check(std::string_view(e.what()).size() > 0, "empty json::exception message");
    return 0;
  } catch (const std::exception& e) {
    finding("json::parse threw something other than json::exception", e.what());
  }
  try {
    check_accepted(params_from_json(parsed));
  } catch (const ParamError& e) {
    check(!e.key().empty(), "ParamError without a key", e.what());
    check_message(e.key(), 1000);
    check_message(e.what(), 2000);
    // The server sends both back in a JSON error reply.
    try {
      (void)nlohmann::json({{"message", e.what()}, {"field", e.key()}}).dump();
    } catch (const std::exception& dump_error) {
      finding("ParamError cannot be written as JSON", dump_error.what());
    }
  } catch (const std::exception& e) {
    finding("params_from_json threw something other than ParamError", e.what());
  }
  return 0;
}

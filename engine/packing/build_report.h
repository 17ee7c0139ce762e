#pragma once
// What an operator needs to know of a packed build, as JSON: every part with its file, turn
// and offset in mm, the build's height, and the print estimate as enhance's report gives it
// (layers, print_minutes at the nominal, fastest and slowest rate, drying_minutes), and how full it
// is (packing density = the parts' volume / (bed X x bed Y x build height)), and what the same
// parts would take printed one by one ("one_by_one": layers, nominal print_minutes and
// drying_minutes summed over the parts, each at its own height).

#include <span>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/geometry/print_estimate.h"
#include "engine/packing/build_packer.h"

namespace countershade {

struct BuildFiles {
  std::vector<std::string> build_files;  // one per build, the name written
  std::vector<std::string> part_files;   // one per part given to the packer
};

/// The report of a packing: one entry per build, in order, estimated for options.printer.
/// Throws ParamError("layer_mm") for a layer the printer does not print.
nlohmann::json build_report_json(const PackResult& result, const PackOptions& options,
                                 const BuildFiles& files, double layer_mm);

}  // namespace countershade

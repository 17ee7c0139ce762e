#pragma once
// The front door of packing, shared by `countershade pack` and the server's builds: finished
// parts read from their files, packed into builds of a printer (PackOptions::printer), and each
// build written as one VRML file (one Shape per part, its own per-vertex colours, coordinates
// already placed) with its pictures from above and from the front, then the build report. Every
// file is written to a temporary name and renamed when complete (engine/base/atomic_file.h).
//
// Builds beyond max_builds are packed (so the report can say how many are needed) but not
// written: the server prints one build per request and hands back the parts left over.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/base/run_control.h"
#include "engine/packing/build_packer.h"

namespace countershade {

/// One finished part: the mesh file enhance wrote (result.ply), in mm with its colours.
struct PackInput {
  std::string name;  // what the report calls it: the file for the CLI, the job id for the server
  std::filesystem::path file;
};

struct PackOutputs {
  /// BUILD.wrl; BUILD-1.wrl, BUILD-2.wrl, ... for several builds. BUILD.3mf writes 3MF (an
  /// object and a build item per part) instead of VRML.
  std::filesystem::path build;
  std::optional<std::filesystem::path> top_picture;    // PNG, numbered like the builds
  std::optional<std::filesystem::path> front_picture;  // PNG, numbered like the builds
  std::optional<std::filesystem::path> report;         // the report's JSON
  /// Builds written (and reported); 0 = all that are needed. With 1, the files carry no number.
  std::size_t max_builds = 0;
};

struct PackBuildResult {
  /// build_report_json() of the builds written, plus "builds_needed" (all the packing made).
  nlohmann::json report;
  PackResult packing;                        // every build, also those not written
  std::vector<std::filesystem::path> files;  // written, in order
};

/// Reads every part (a part without colours is grey). Throws MeshFormatError or IoError naming
/// the file. Reports Stage::read.
std::vector<PackPart> read_pack_parts(std::span<const PackInput> inputs,
                                      const RunControl& control = {});

/// Packs the parts and writes the builds, their pictures and the report. Throws ParamError
/// ("gap_mm", "voxel_mm", "layer_mm"), PartDoesNotFitError, Canceled, and IoError saying what
/// could not be written ("cannot write the build: ...", "cannot write the build report: ...").
/// Reports Stage::packing and Stage::write.
PackBuildResult pack_build(std::span<const PackPart> parts, const PackOptions& options,
                           double layer_mm, const PackOutputs& outputs,
                           const RunControl& control = {});

}  // namespace countershade

#pragma once
// The seam between the job service and the engine: the server holds no geometry, it only
// calls these. EngineAdapter (engine_adapter.h) is the real engine; tests of queueing and
// HTTP policy may substitute their own.

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/mesh_reader.h"
#include "engine/run_control.h"

namespace countershade::server {

/// Neither the content nor the file name names a mesh format the engine reads (HTTP 415).
class UnsupportedFormat : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class JobEngine {
 public:
  virtual ~JobEngine() = default;
  /// The params as applied (every key); throws ParamError naming the key.
  virtual nlohmann::json apply_params(const nlohmann::json& request) = 0;
  /// The format from the file's first bytes, else from `filename`'s extension; throws
  /// UnsupportedFormat when neither names one.
  virtual MeshFormat recognise(const std::filesystem::path& file, const std::string& filename) = 0;
  /// Parses the header only; throws MeshFormatError for an unreadable mesh.
  virtual MeshHeader probe(const std::filesystem::path& file) = 0;
  /// Runs the pipeline and writes result.wrl, result.ply and report.json into out_dir, each
  /// atomically. Returns the report. Throws the engine's errors (Cancelled on a stop).
  virtual nlohmann::json run(const std::filesystem::path& input, const nlohmann::json& params,
                             const std::filesystem::path& out_dir, const RunControl& control) = 0;
};

}  // namespace countershade::server

#pragma once
// The seam between the job service and the engine: the server holds no geometry, it only
// calls these. EngineAdapter (engine_adapter.h) is the real engine; tests of queueing and
// HTTP policy may substitute their own.

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/base/run_control.h"
#include "engine/io/mesh_reader.h"
#include "engine/packing/build_packer.h"
#include "engine/pipeline/enhance_report.h"
#include "engine/printers/builtin_profiles.h"
#include "engine/printers/printer_profile.h"

namespace countershade::server {

/// A picture of a finished job (GET /api/v1/jobs/{id}/preview.png). Names, not engine types:
/// the router checks them (preview_route.h); the engine renders.
struct PreviewRequest {
  std::string kind = "enhanced";  // plain, enhanced, opaque, color
  std::string view = "front";     // front, back, left, right, top
  int size_px = 512;

  /// Its name in the job's previews/ folder: "enhanced-front-512.png".
  std::string file_name() const {
    return kind + "-" + view + "-" + std::to_string(size_px) + ".png";
  }
};

/// The previews every succeeded job has from its run on, so that a page shows them at once.
inline const PreviewRequest kDefaultPreviews[] = {{"plain", "front", 512},
                                                  {"enhanced", "front", 512}};

/// A job has no stored preview inputs (it ran before the server kept them): HTTP 404.
class PreviewUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Neither the content nor the file name names a mesh format the engine reads (HTTP 415).
class UnsupportedFormat : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A build to plan (POST /api/v1/builds): finished jobs' results packed into one build of the
/// printer's profile.
struct BuildPlanRequest {
  struct Part {
    std::string job_id;
    std::filesystem::path file;  // the job's result.ply (mm, coloured)
  };
  std::vector<Part> parts;
  double gap_mm = 2.0;
  PackOptions::Rotation rotation = PackOptions::Rotation::quarter;  // free: 15-degree steps
  std::filesystem::path out_dir;  // gets result.wrl, top.png, front.png and report.json
  PrinterProfile printer = default_profile();  // the bed, height limit, layer and estimates
};

/// What planning made: the first build written, the parts left for another.
struct BuildPlan {
  nlohmann::json report;  // report.json's contents (the first build; its parts by job_id)
  std::vector<std::string> left_over_jobs;  // not in the build, in request order
  int builds_needed = 1;                    // for all the parts
};

/// A part that fits the build volume in no allowed turn (HTTP 422): the job named.
class PartTooLarge : public std::runtime_error {
 public:
  PartTooLarge(std::string job_id, const std::string& message)
      : std::runtime_error(message), job_id_(std::move(job_id)) {}
  const std::string& job_id() const { return job_id_; }

 private:
  std::string job_id_;
};

/// Refuses a part of this size before a build is planned: throws PartTooLarge when its
/// bounding box with the gap around it fits the printer's volume in no allowed turn.
void check_build_part(const std::string& job_id, double size_x_mm, double size_y_mm,
                      double size_z_mm, double gap_mm, PackOptions::Rotation rotation,
                      const PrinterProfile& printer);
/// The real engine's packing (engine/builds/pack_build.h): writes the files atomically, the
/// report last. Throws PartTooLarge, the engine's errors, Canceled on a stop.
BuildPlan plan_build_with_engine(const BuildPlanRequest& request, const RunControl& control);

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
  /// Runs the pipeline and writes result.wrl, .ply, .3mf, .obj and report.json into out_dir, each
  /// atomically, and what previews need: preview inputs and previews/<kDefaultPreviews>.
  /// Returns the report (report.json holds its to_json). Throws the engine's errors (Canceled
  /// on a stop).
  virtual EnhanceReport run(const std::filesystem::path& input, const nlohmann::json& params,
                            const std::filesystem::path& out_dir, const RunControl& control) = 0;
  /// Renders a preview of the job whose run() wrote job_dir, as a PNG written atomically to
  /// png_path. Slow (a second or more): never call it on an I/O thread. Throws
  /// PreviewUnavailable when job_dir holds no preview inputs, Canceled on a stop.
  virtual void render_preview(const std::filesystem::path& job_dir, const PreviewRequest& request,
                              const std::filesystem::path& png_path, const RunControl& control) = 0;
  /// Plans a build; the real engine's by default, so that engines substituting runs still pack.
  virtual BuildPlan plan_build(const BuildPlanRequest& request, const RunControl& control) {
    return plan_build_with_engine(request, control);
  }
};

}  // namespace countershade::server

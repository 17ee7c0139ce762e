// The typed report: its JSON keeps report.json's shape, reads back to the same report, and a
// broken one is refused with the path of what is wrong.
#include "engine/pipeline/enhance_report.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/base/errors.h"
#include "engine/io/mesh_writer.h"
#include "engine/pipeline/enhance.h"
#include "support/test_dirs.h"
#include "support/test_meshes.h"

namespace countershade {
namespace {

using nlohmann::json;

Params quick_params() {
  Params p;
  p.rays = 16;
  p.height_mm = 30;
  return p;
}

const json& real_report() {
  static const json report =
      to_json(enhance(testing::make_icosphere(1.0, 2), quick_params()).report);
  return report;
}

std::set<std::string> keys(const json& object) {
  std::set<std::string> names;
  for (const auto& [key, value] : object.items()) names.insert(key);
  return names;
}

/// The message of the ReportError that report_from_json throws, or "" when it accepts.
std::string refusal(const json& report) {
  try {
    report_from_json(report);
  } catch (const ReportError& e) {
    return e.what();
  }
  return "";
}

TEST(EnhanceReport, JsonHasReportJsonsKeys) {
  const json& r = real_report();
  EXPECT_EQ(keys(r),
            (std::set<std::string>{"engine", "input", "mesh", "params", "estimate",
                                   "ambient_occlusion", "shading", "detail_score", "seconds"}));
  EXPECT_EQ(keys(r["engine"]), (std::set<std::string>{"name", "version"}));
  // A mesh handed over in memory has no file: null name and format, no counts as read.
  EXPECT_EQ(keys(r["input"]),
            (std::set<std::string>{"file", "format", "polygons_read", "triangles_read",
                                   "vertices_welded", "had_colors"}));
  EXPECT_TRUE(r["input"]["file"].is_null());
  EXPECT_EQ(keys(r["mesh"]),
            (std::set<std::string>{"input_vertices", "input_triangles", "degenerate_faces_removed",
                                   "duplicate_faces_removed", "unreferenced_vertices_removed",
                                   "non_manifold_faces", "boundary_edges", "non_manifold_edges",
                                   "connected_components", "vertices", "triangles"}));
  EXPECT_EQ(keys(r["estimate"]),
            (std::set<std::string>{"size_mm", "scale_mm_per_unit", "shrunk_to_fit", "rotation",
                                   "layer_mm", "layers", "print_minutes", "drying_minutes",
                                   "volume_cm3", "area_mm2", "closed"}));
  EXPECT_EQ(keys(r["estimate"]["size_mm"]), (std::set<std::string>{"x", "y", "z"}));
  EXPECT_EQ(keys(r["estimate"]["print_minutes"]),
            (std::set<std::string>{"nominal", "fastest", "slowest"}));
  EXPECT_EQ(r["estimate"]["layers"], 295);  // ceil(30 / 0.102)
  EXPECT_TRUE(r["estimate"]["layers"].is_number_integer());
  EXPECT_EQ(keys(r["ambient_occlusion"]),
            (std::set<std::string>{"mean", "min", "p05", "median", "p95", "max", "rays_cast",
                                   "rays_per_second"}));
  EXPECT_TRUE(r["ambient_occlusion"]["rays_cast"].is_number_float());
  EXPECT_EQ(keys(r["shading"]),
            (std::set<std::string>{"amplitude", "normaliser", "clamped_vertices",
                                   "clipped_fraction", "difference"}));
  EXPECT_EQ(keys(r["shading"]["difference"]),
            (std::set<std::string>{"mean", "min", "p05", "median", "p95", "max"}));
  EXPECT_EQ(keys(r["detail_score"]), (std::set<std::string>{"plain", "enhanced", "plain_error",
                                                            "enhanced_error", "band_mm"}));
  EXPECT_EQ(keys(r["seconds"]),
            (std::set<std::string>{"prepare", "size", "ray_scene", "ambient_occlusion",
                                   "scattering", "shading", "detail_score", "total"}));
  EXPECT_EQ(r["params"], params_to_json(quick_params()));
}

class EnhanceReportFile : public testing::TempDirTest {};

TEST_F(EnhanceReportFile, AFileRunRecordsTheFileAndItsReadSeconds) {
  const auto path = dir_ / "ball.ply";
  write_ply(path, testing::make_icosphere(1.0, 2), {});
  const json r = to_json(enhance_file(path, quick_params()).report);
  EXPECT_EQ(r["input"]["file"], "ball.ply");
  EXPECT_EQ(r["input"]["format"], "ply");
  EXPECT_EQ(r["input"]["vertices"], 162);
  EXPECT_EQ(r["input"]["triangles"], 320);
  EXPECT_TRUE(r["seconds"].contains("read"));
  EXPECT_EQ(to_json(report_from_json(json::parse(r.dump(2)))), r);
}

TEST(EnhanceReport, RoundTripsThroughJsonText) {
  const json& r = real_report();
  const EnhanceReport back = report_from_json(json::parse(r.dump(2)));
  EXPECT_EQ(to_json(back), r);
  EXPECT_EQ(back.estimate.estimate.layers, 295);
  EXPECT_DOUBLE_EQ(back.estimate.estimate.height_mm, back.estimate.size_mm.z);
  EXPECT_FALSE(back.output);

  json with_output = r;
  with_output["output"] = "ball.wrl";
  EXPECT_EQ(report_from_json(with_output).output, "ball.wrl");
  EXPECT_EQ(to_json(report_from_json(with_output)), with_output);
}

TEST(EnhanceReport, ReportsOfEarlierJobsWithoutPredictedErrorsStillParse) {
  // Jobs finished before the detail score became the predicted error stored only its two
  // scores (and "percentile" as the default amplitude); printing them must still work.
  json old = real_report();
  old["detail_score"] = {{"plain", 0.777}, {"enhanced", 0.89}};
  old["shading"]["amplitude"] = "percentile";
  const EnhanceReport back = report_from_json(old);
  EXPECT_EQ(back.detail_score.plain, 0.777);
  EXPECT_EQ(back.detail_score.enhanced_error, 0.0);
  EXPECT_EQ(back.shading.amplitude, ShadingAmplitude::percentile);
}

TEST(EnhanceReport, FieldsWithoutValuesRoundTripAsEmptyObjects) {
  EnhanceReport report = report_from_json(real_report());
  report.ambient_occlusion.accessibility.reset();
  report.shading.difference.reset();
  const json j = to_json(report);
  EXPECT_EQ(keys(j["ambient_occlusion"]), (std::set<std::string>{"rays_cast", "rays_per_second"}));
  EXPECT_EQ(j["shading"]["difference"], json::object());
  const EnhanceReport back = report_from_json(j);
  EXPECT_FALSE(back.ambient_occlusion.accessibility);
  EXPECT_FALSE(back.shading.difference);
  EXPECT_FALSE(field_statistics({}));
}

TEST(EnhanceReport, BrokenReportsNameTheMember) {
  json r = real_report();
  r["estimate"].erase("layers");
  EXPECT_EQ(refusal(r), "report: estimate.layers: missing");

  r = real_report();
  r["estimate"]["layers"] = "many";
  EXPECT_EQ(refusal(r), "report: estimate.layers: expected an integer");

  r = real_report();
  r["estimate"]["print_minutes"]["nominal"] = nullptr;
  EXPECT_EQ(refusal(r), "report: estimate.print_minutes.nominal: expected a number");

  r = real_report();
  r["estimate"] = 3;
  EXPECT_EQ(refusal(r), "report: estimate: expected an object");

  r = real_report();
  r["ambient_occlusion"].erase("p05");  // some statistics without the others
  EXPECT_EQ(refusal(r), "report: ambient_occlusion.p05: missing");

  r = real_report();
  r["mesh"]["vertices"] = -1;
  EXPECT_EQ(refusal(r), "report: mesh.vertices: expected a count (an integer >= 0)");

  r = real_report();
  r["shading"]["amplitude"] = "loud";
  EXPECT_EQ(refusal(r),
            "report: shading.amplitude: expected \"optimised\", \"balanced\" or \"percentile\"");

  r = real_report();
  r["params"]["rays"] = 1;
  EXPECT_EQ(refusal(r).rfind("report: params.rays: ", 0), 0u) << refusal(r);

  EXPECT_EQ(refusal(json::array()), "report: expected an object");
  EXPECT_EQ(refusal(json::object()), "report: engine: missing");
  try {
    report_from_json(json{{"estimate", 1}});
  } catch (const ReportError& e) {
    EXPECT_EQ(e.key(), "engine");
  }
}

}  // namespace
}  // namespace countershade

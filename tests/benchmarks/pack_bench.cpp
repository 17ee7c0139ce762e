// Packing many parts into Z450 builds (issue 14), against a shelf packing of the same parts'
// bounding boxes. Prints, for each set of parts: builds needed, each build's height, the
// packing density (the parts' solid volume / (203 x 254 x build height), over all builds),
// seconds and peak memory of the packer; and the same density and builds for the baseline.
//
//   build/tests/benchmarks/pack_bench [--mesh=PATH] [--gap-mm=2] [--voxel-mm=1]
//   [--rotate=quarter|free|none]
//
// The parts are made from the sample scan (../shared/meshes/stanford-bunny.obj unless --mesh):
// copies sized to heights spread evenly from 20 to 80 mm, turned three ways in turn (standing,
// on its back, turned to its lowest height), as a lab's mix of prints would be. Sets:
//   mix30        30 parts, 20 .. 80 mm
//   mix30-small  the same without its largest sixth (the five parts above 70 mm)
//   mix50        50 parts, 20 .. 80 mm (the time and memory target: 60 s, 1 GiB)
// Each set is packed in a child process, so that its peak memory (the child's maxrss) is its
// own. The baseline: boxes grown by the gap, the tallest first, on shelves (rows along X, rows
// stacked along Y, layers stacked in Z, a new build when a layer does not fit), each box turned
// a quarter when that makes its row shallower.

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "engine/geometry/print_size.h"
#include "engine/io/mesh_reader.h"
#include "engine/packing/build_packer.h"

namespace cs = countershade;

namespace {

struct Options {
  std::filesystem::path mesh =
      std::filesystem::path(COUNTERSHADE_SHARED_MESHES) / "stanford-bunny.obj";
  double gap_mm = 2.0;
  double voxel_mm = 1.0;
  cs::PackOptions::Rotation rotation = cs::PackOptions::Rotation::quarter;
};

struct PartSet {
  std::string name;
  std::vector<cs::PackPart> parts;
};

/// `count` copies of the scan at heights spread evenly over [20, 80] mm, turned in turn.
std::vector<cs::PackPart> mixed_parts(const cs::TriangleMesh& scan, int count) {
  constexpr cs::Orientation kTurns[] = {cs::Orientation::y_up, cs::Orientation::keep,
                                        cs::Orientation::min_height};
  std::vector<cs::PackPart> parts;
  for (int i = 0; i < count; ++i) {
    cs::SizeRequest request;
    request.height_mm = 20.0 + 60.0 * i / (count - 1);
    request.orient = kTurns[i % 3];
    const cs::Placement placement = cs::place_for_print(scan.positions, request);
    cs::PackPart part{"part-" + std::to_string(i), scan};
    for (auto& p : part.mesh_mm.positions) p = placement.apply(p);
    parts.push_back(std::move(part));
  }
  return parts;
}

cs::Vec3d box_size(const cs::TriangleMesh& mesh) {
  return cs::bounding_box(mesh.positions).size();
}

struct Outcome {
  int builds = 0;
  std::vector<double> heights_mm;
  double parts_volume_mm3 = 0;
  double density = 0;  // over all builds: parts' volume / (bed area x the builds' heights)
};

double density_of(const cs::BuildVolume& volume, double parts_volume_mm3,
                  const std::vector<double>& heights_mm) {
  double used = 0;
  for (const double h : heights_mm) used += volume.x_mm * volume.y_mm * h;
  return used > 0 ? parts_volume_mm3 / used : 0;
}

/// Shelf packing of the parts' boxes grown by the gap (the baseline).
Outcome shelf_pack(const std::vector<cs::PackPart>& parts, const cs::PackOptions& options,
                   double parts_volume_mm3) {
  struct Box {
    double x, y, z;
  };
  std::vector<Box> boxes;
  for (const auto& part : parts) {
    auto s = box_size(part.mesh_mm);
    // Shallower rows: the longer side along X.
    if (s.y > s.x) std::swap(s.x, s.y);
    boxes.push_back({s.x + options.gap_mm, s.y + options.gap_mm, s.z});
  }
  std::sort(boxes.begin(), boxes.end(), [](const Box& a, const Box& b) { return a.z > b.z; });
  const auto& v = options.printer.volume;
  const double bed_x = v.x_mm - options.gap_mm, bed_y = v.y_mm - options.gap_mm;
  Outcome out;
  double layer_z = 0, layer_h = 0;  // the open layer's floor and height
  double row_y = 0, row_depth = 0, row_x = 0;
  auto close_build = [&] {
    out.heights_mm.push_back(layer_z + layer_h);
    layer_z = layer_h = row_y = row_depth = row_x = 0;
  };
  for (const Box& b : boxes) {
    if (row_x + b.x > bed_x) {  // next row
      row_y += row_depth;
      row_x = row_depth = 0;
    }
    if (row_y + b.y > bed_y) {  // next layer
      layer_z += layer_h + options.gap_mm;
      layer_h = row_y = row_x = row_depth = 0;
    }
    if (layer_z + b.z > v.z_mm) {  // next build
      layer_z -= options.gap_mm;
      close_build();
    }
    row_x += b.x;
    row_depth = std::max(row_depth, b.y);
    layer_h = std::max(layer_h, b.z);
  }
  close_build();
  out.builds = static_cast<int>(out.heights_mm.size());
  out.parts_volume_mm3 = parts_volume_mm3;
  out.density = density_of(v, parts_volume_mm3, out.heights_mm);
  return out;
}

std::string heights_text(const std::vector<double>& heights_mm) {
  std::string text;
  for (const double h : heights_mm) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%s%.1f", text.empty() ? "" : " + ", h);
    text += buffer;
  }
  return text;
}

PartSet make_set(std::string_view name, const cs::TriangleMesh& scan) {
  PartSet set{std::string(name), {}};
  if (name == "mix50") {
    set.parts = mixed_parts(scan, 50);
  } else {
    set.parts = mixed_parts(scan, 30);
    if (name == "mix30-small") {
      std::erase_if(set.parts, [](const cs::PackPart& part) {
        return box_size(part.mesh_mm).z > 70.0 + 1e-6;
      });
    }
  }
  return set;
}

/// Makes and packs the set in a child process, whose peak memory is then the set's and the
/// packer's alone, and prints its row; the baseline in the parent.
void run_set(std::string_view name, const cs::TriangleMesh& scan, const cs::PackOptions& options) {
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) std::exit(2);
  const pid_t child = fork();
  if (child == 0) {
    close(pipe_fds[0]);
    const PartSet set = make_set(name, scan);
    const auto start = std::chrono::steady_clock::now();
    const cs::PackResult result = cs::pack_builds(set.parts, options);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    double volume = 0;
    std::string heights;
    for (const auto& build : result.builds) {
      volume += build.parts_volume_mm3;
      heights += std::to_string(build.height_mm) + " ";
    }
    const std::string message = std::to_string(seconds) + " " + std::to_string(volume) + " " +
                                std::to_string(result.builds.size()) + " " + heights;
    if (write(pipe_fds[1], message.data(), message.size()) < 0) _exit(2);
    _exit(0);
  }
  close(pipe_fds[1]);
  std::string message;
  char buffer[256];
  for (ssize_t n; (n = read(pipe_fds[0], buffer, sizeof buffer)) > 0;) message.append(buffer, n);
  close(pipe_fds[0]);
  int status = 0;
  rusage usage{};
  wait4(child, &status, 0, &usage);
  const PartSet set = make_set(name, scan);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || message.empty()) {
    std::printf("| %s | packer failed (status %d) |\n", set.name.c_str(), status);
    return;
  }
  double seconds = 0, volume = 0;
  int builds = 0, used = 0;
  std::sscanf(message.c_str(), "%lf %lf %d %n", &seconds, &volume, &builds, &used);
  std::vector<double> heights;
  for (const char* p = message.c_str() + used; *p != '\0';) {
    char* end = nullptr;
    const double h = std::strtod(p, &end);
    if (end == p) break;
    heights.push_back(h);
    p = end;
  }
  const Outcome packed{builds, heights, volume,
                       density_of(options.printer.volume, volume, heights)};
  const Outcome shelf = shelf_pack(set.parts, options, volume);
  std::printf("| %s | %zu | %d | %s | %.1f %% | %d | %s | %.1f %% | %.2f | %.1f | %.0f |\n",
              set.name.c_str(), set.parts.size(), packed.builds,
              heights_text(packed.heights_mm).c_str(), 100 * packed.density, shelf.builds,
              heights_text(shelf.heights_mm).c_str(), 100 * shelf.density,
              shelf.density > 0 ? packed.density / shelf.density : 0.0, seconds,
              static_cast<double>(usage.ru_maxrss) / 1024.0);
  std::fflush(stdout);
}

bool take(std::string_view arg, std::string_view key, std::string& value) {
  if (!arg.starts_with(key)) return false;
  value = std::string(arg.substr(key.size()));
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    std::string value;
    if (take(argv[i], "--mesh=", value)) {
      options.mesh = value;
    } else if (take(argv[i], "--gap-mm=", value)) {
      options.gap_mm = std::stod(value);
    } else if (take(argv[i], "--voxel-mm=", value)) {
      options.voxel_mm = std::stod(value);
    } else if (take(argv[i], "--rotate=", value) && cs::rotation_from_name(value)) {
      options.rotation = *cs::rotation_from_name(value);
    } else {
      std::fprintf(stderr,
                   "usage: pack_bench [--mesh=PATH] [--gap-mm=G] [--voxel-mm=V] "
                   "[--rotate=quarter|free|none]\n");
      return 2;
    }
  }
  if (!std::filesystem::exists(options.mesh)) {
    std::printf("SKIP: the sample scan %s is absent (../shared/meshes beside the repository)\n",
                options.mesh.c_str());
    return 0;
  }
  const cs::TriangleMesh scan = cs::read_mesh(options.mesh).mesh;
  cs::PackOptions pack;
  pack.gap_mm = options.gap_mm;
  pack.voxel_mm = options.voxel_mm;
  pack.rotation = options.rotation;

  std::printf("%s, %zu vertices; gap %.1f mm, voxels %.2f mm, turns: %s; %ld cores\n\n",
              options.mesh.filename().c_str(), scan.positions.size(), pack.gap_mm, pack.voxel_mm,
              std::string(cs::rotation_name(pack.rotation)).c_str(), sysconf(_SC_NPROCESSORS_ONLN));
  std::printf(
      "| set | parts | builds | heights mm | density | shelf builds | shelf heights mm | shelf "
      "density | density / shelf | seconds | peak MiB |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const char* name : {"mix30", "mix30-small", "mix50"}) run_set(name, scan, pack);
  return 0;
}

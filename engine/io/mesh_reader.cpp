// The front door of mesh reading: loads the file in large blocks, recognises the format from
// the content (extension as a fallback), and hands the bytes to that format's parser. Files and
// memory take the same path, so fuzzers and uploads exercise exactly what the CLI runs.

#include "engine/io/mesh_reader.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <memory>

#include "engine/base/os_error.h"
#include "engine/io/detail/binary_cursor.h"
#include "engine/io/detail/draco_reader.h"
#include "engine/io/detail/obj_reader.h"
#include "engine/io/detail/off_reader.h"
#include "engine/io/detail/parse_input.h"
#include "engine/io/detail/ply_reader.h"
#include "engine/io/detail/stl_reader.h"
#include "engine/io/detail/text_scanner.h"
#include "engine/io/detail/vrml_reader.h"

namespace countershade {
namespace {

/// Bytes a probe reads: enough for any sane header, small enough to answer an upload fast.
constexpr std::size_t kProbeBytes = std::size_t{1} << 20;
/// Bytes sniff_format looks at when the whole file is at hand.
constexpr std::size_t kSniffBytes = std::size_t{64} << 10;
constexpr std::size_t kReadBlockBytes = std::size_t{16} << 20;

/// A file's bytes (or its head) in one uninitialised block, and the file's full size.
struct FileBytes {
  std::unique_ptr<std::byte[]> data;
  std::size_t size = 0;
  std::uint64_t file_size = 0;
  std::span<const std::byte> bytes() const { return {data.get(), size}; }
};

class Descriptor {
 public:
  explicit Descriptor(int fd) : fd_(fd) {}
  ~Descriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  Descriptor(const Descriptor&) = delete;
  Descriptor& operator=(const Descriptor&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

FileBytes load_file(const std::filesystem::path& path, std::size_t max_bytes,
                    const RunControl& control) {
  const Descriptor fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) throw detail::os_error("cannot open", path, errno);
  struct stat info {};
  if (::fstat(fd.get(), &info) != 0) throw detail::os_error("cannot stat", path, errno);
  if (S_ISDIR(info.st_mode)) throw detail::os_error("cannot read", path, EISDIR);
  if (!S_ISREG(info.st_mode)) {
    throw IoError("cannot read " + path.string() + ": not a regular file");
  }
  FileBytes file;
  file.file_size = static_cast<std::uint64_t>(info.st_size);
  const std::size_t wanted =
      static_cast<std::size_t>(std::min<std::uint64_t>(file.file_size, max_bytes));
  file.data = std::make_unique_for_overwrite<std::byte[]>(std::max<std::size_t>(wanted, 1));
  // A file that shrinks while being read yields what was there; one that grows is cut at the
  // size it had when opened.
  while (file.size < wanted) {
    control.checkpoint();
    const std::size_t block = std::min(kReadBlockBytes, wanted - file.size);
    const ssize_t got = ::read(fd.get(), file.data.get() + file.size, block);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) throw detail::os_error("cannot read", path, errno);
    if (got == 0) break;
    file.size += static_cast<std::size_t>(got);
  }
  if (file.size < wanted) file.file_size = file.size;
  return file;
}

std::string_view as_text(std::span<const std::byte> bytes) {
  return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

bool starts_with_keyword(std::string_view text, std::string_view keyword) {
  if (!text.starts_with(keyword)) return false;
  return text.size() == keyword.size() || detail::is_blank(text[keyword.size()]) ||
         text[keyword.size()] == '\n';
}

/// Looks at the first lines after comments: an OFF keyword, or OBJ statements.
std::optional<MeshFormat> sniff_text(std::string_view text) {
  static constexpr std::string_view kObjKeywords[] = {"v", "vt", "vn", "vp", "f",      "o",
                                                      "g", "s",  "l",  "p",  "mtllib", "usemtl"};
  detail::TextScanner scan(text, "");
  std::string_view line;
  bool obj_statements = false;
  // The last line of a head may be cut short, so it decides nothing.
  while (scan.next_line(line) && (scan.offset() < text.size() || text.ends_with('\n'))) {
    detail::Tokens tokens(line);
    std::string_view word;
    if (!tokens.next(word) || word.front() == '#') continue;
    if (!obj_statements && detail::is_off_keyword(word)) return MeshFormat::off;
    if (std::find(std::begin(kObjKeywords), std::end(kObjKeywords), word) ==
        std::end(kObjKeywords)) {
      return std::nullopt;
    }
    if (word == "v" || word == "f") return MeshFormat::obj;
    obj_statements = true;
  }
  return obj_statements ? std::optional(MeshFormat::obj) : std::nullopt;
}

bool binary_stl_size_matches(std::span<const std::byte> head, std::uint64_t file_size) {
  if (head.size() < 84) return false;
  const auto triangles = detail::load<std::uint32_t>(head.data() + 80, std::endian::little);
  return file_size == 84 + 50 * std::uint64_t{triangles};
}

/// Content first, then the extension; throws when neither names a format we read.
MeshFormat detect_format(std::span<const std::byte> head, std::uint64_t file_size,
                         std::string_view source_name) {
  if (const auto sniffed = sniff_format(head.first(std::min(head.size(), kSniffBytes)))) {
    return *sniffed;
  }
  if (binary_stl_size_matches(head, file_size)) return MeshFormat::stl;
  if (const auto by_name = format_from_extension(std::filesystem::path(source_name))) {
    return *by_name;
  }
  throw MeshFormatError(
      {std::string(source_name), std::nullopt, 0},
      "not a mesh format this engine reads (PLY, OBJ, OFF, STL, Draco .drc, VRML 2.0 .wrl, "
      "glTF 2.0 .gltf and .glb)");
}

[[noreturn]] void fail_empty(std::string_view source_name) {
  throw MeshFormatError({std::string(source_name), std::nullopt, 0}, "empty file");
}

ReadResult parse(const detail::ParseInput& input, MeshFormat format) {
  switch (format) {
    case MeshFormat::ply:
      return detail::read_ply(input);
    case MeshFormat::obj:
      return detail::read_obj(input);
    case MeshFormat::off:
      return detail::read_off(input);
    case MeshFormat::stl:
      return detail::read_stl(input);
    case MeshFormat::drc:
      return detail::read_drc(input);
    case MeshFormat::wrl:
      return detail::read_wrl(input);
    case MeshFormat::gltf:
    case MeshFormat::glb:
      throw MeshFormatError({std::string(input.name), std::nullopt, std::nullopt},
                            "glTF is read with its textures (engine/io/textured_reader.h)");
  }
  throw std::invalid_argument("unknown mesh format");
}

/// A GLB's 12-byte header: magic, version 2, and a length that is the file's. The counts live
/// in its JSON chunk's accessors, which only the textured reader parses.
MeshHeader probe_glb(const detail::ParseInput& input) {
  const auto fail = [&](const std::string& why) {
    throw MeshFormatError({std::string(input.name), std::nullopt, 0}, why);
  };
  if (input.bytes.size() < 12) fail("a GLB header is 12 bytes; the file is shorter");
  const auto version = detail::load<std::uint32_t>(input.bytes.data() + 4, std::endian::little);
  const auto length = detail::load<std::uint32_t>(input.bytes.data() + 8, std::endian::little);
  if (version != 2) fail("GLB version " + std::to_string(version) + " (only glTF 2.0 is read)");
  if (length != input.file_size) {
    fail("the GLB header says " + std::to_string(length) + " bytes, the file has " +
         std::to_string(input.file_size) + " (truncated?)");
  }
  return {MeshFormat::glb, std::nullopt, std::nullopt, true};
}

/// A .gltf is a JSON object with an "asset" (glTF 2.0 requires it; in a file longer than the
/// probe's head it may come after embedded buffers, so only a whole file is asked for it).
MeshHeader probe_gltf(const detail::ParseInput& input) {
  const std::string_view text = input.text();
  const auto start = text.find_first_not_of(" \t\r\n");
  const bool whole = input.bytes.size() == input.file_size;
  if (start == std::string_view::npos || text[start] != '{' ||
      (whole && text.find("\"asset\"") == std::string_view::npos)) {
    throw MeshFormatError({std::string(input.name), 1, std::nullopt},
                          "not glTF JSON (no top-level object with an \"asset\")");
  }
  return {MeshFormat::gltf, std::nullopt, std::nullopt, false};
}

MeshHeader probe(const detail::ParseInput& input, MeshFormat format) {
  switch (format) {
    case MeshFormat::ply:
      return detail::probe_ply(input);
    case MeshFormat::off:
      return detail::probe_off(input);
    case MeshFormat::stl:
      return detail::probe_stl(input);
    case MeshFormat::drc:
      return detail::probe_drc(input);
    case MeshFormat::wrl:
      return detail::probe_wrl(input);
    case MeshFormat::glb:
      return probe_glb(input);
    case MeshFormat::gltf:
      return probe_gltf(input);
    case MeshFormat::obj:
      // OBJ has no header: its first statements must look like OBJ.
      if (sniff_text(input.text().substr(0, kSniffBytes)) != MeshFormat::obj) {
        throw MeshFormatError({std::string(input.name), 1, std::nullopt},
                              "no OBJ statements (v, f, ...) at the start of the file");
      }
      return {MeshFormat::obj, std::nullopt, std::nullopt, false};
  }
  throw std::invalid_argument("unknown mesh format");
}

}  // namespace

std::string_view format_name(MeshFormat format) {
  switch (format) {
    case MeshFormat::ply:
      return "ply";
    case MeshFormat::obj:
      return "obj";
    case MeshFormat::off:
      return "off";
    case MeshFormat::stl:
      return "stl";
    case MeshFormat::drc:
      return "drc";
    case MeshFormat::wrl:
      return "wrl";
    case MeshFormat::gltf:
      return "gltf";
    case MeshFormat::glb:
      return "glb";
  }
  return "unknown";
}

std::optional<MeshFormat> format_from_extension(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (MeshFormat format : {MeshFormat::ply, MeshFormat::obj, MeshFormat::off, MeshFormat::stl,
                            MeshFormat::drc, MeshFormat::wrl, MeshFormat::gltf, MeshFormat::glb}) {
    if (extension.size() > 1 && extension.substr(1) == format_name(format)) return format;
  }
  return std::nullopt;
}

std::optional<MeshFormat> sniff_format(std::span<const std::byte> head) {
  const std::string_view text = as_text(head);
  if (text.starts_with("ply\n") || text.starts_with("ply\r\n")) return MeshFormat::ply;
  if (text.starts_with("DRACO")) return MeshFormat::drc;
  if (text.starts_with("glTF")) return MeshFormat::glb;
  // Before the text formats: to OBJ's sniffing a VRML header is a comment.
  if (detail::is_vrml_header(text)) return MeshFormat::wrl;
  std::string_view rest = text;
  while (!rest.empty() && (detail::is_blank(rest.front()) || rest.front() == '\n')) {
    rest.remove_prefix(1);
  }
  if (starts_with_keyword(rest, "solid")) return MeshFormat::stl;
  return sniff_text(text);
}

MeshHeader probe_mesh(const std::filesystem::path& path) {
  const FileBytes file = load_file(path, kProbeBytes, {});
  const std::string name = path.string();
  if (file.size == 0) fail_empty(name);
  const MeshFormat format = detect_format(file.bytes(), file.file_size, name);
  const RunControl control;
  return probe({file.bytes(), file.file_size, name, control}, format);
}

MeshHeader probe_mesh(std::span<const std::byte> bytes, std::string_view source_name) {
  if (bytes.empty()) fail_empty(source_name);
  const MeshFormat format = detect_format(bytes, bytes.size(), source_name);
  const RunControl control;
  return probe({bytes, bytes.size(), source_name, control}, format);
}

ReadResult read_mesh(const std::filesystem::path& path, const RunControl& control) {
  const FileBytes file = load_file(path, SIZE_MAX, control);
  const std::string name = path.string();
  if (file.size == 0) fail_empty(name);
  return parse({file.bytes(), file.size, name, control},
               detect_format(file.bytes(), file.size, name));
}

ReadResult read_mesh(std::span<const std::byte> bytes, MeshFormat format,
                     std::string_view source_name, const RunControl& control) {
  if (bytes.empty()) fail_empty(source_name);
  return parse({bytes, bytes.size(), source_name, control}, format);
}

ReadResult read_ply_with_fields(const std::filesystem::path& path,
                                std::vector<VertexFieldValues>& fields, const RunControl& control) {
  const FileBytes file = load_file(path, SIZE_MAX, control);
  const std::string name = path.string();
  if (file.size == 0) fail_empty(name);
  fields.clear();
  return detail::read_ply_fields({file.bytes(), file.size, name, control}, &fields);
}

}  // namespace countershade

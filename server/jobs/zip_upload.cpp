#include "server/jobs/zip_upload.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>

#include "engine/base/errors.h"
#include "server/jobs/service_error.h"
#include "server/jobs/upload_file.h"
#include "server/jobs/zip_handle.h"

namespace countershade::server {
namespace {

// Small entries may compress well (a blank image, a repetitive MTL) and cannot hurt: the
// ratio limit is for those that could fill the disk.
constexpr std::uint64_t kRatioFloorBytes = 1 << 20;
constexpr std::size_t kChunkBytes = 64 * 1024;

struct Entry {
  zip_uint64_t index = 0;
  std::string name;  // without a folder's trailing '/'
  bool folder = false;
  bool skipped = false;  // __MACOSX/
  std::uint64_t size = 0;
};

struct Checked {
  ZipArchive archive;
  std::vector<Entry> entries;
};

[[noreturn]] void refuse(ServiceErrorCode code, const std::string& reason,
                         const std::string& message) {
  throw ServiceError(code, message, "file", reason);
}

[[noreturn]] void bad(const std::string& reason, const std::string& message) {
  refuse(ServiceErrorCode::bad_upload, reason, message);
}

/// The name as shown in messages: control bytes escaped, at most 200 bytes.
std::string shown(std::string_view name) {
  std::string out;
  for (const char c : name.substr(0, 200)) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      std::array<char, 8> hex{};
      std::snprintf(hex.data(), hex.size(), "\\x%02x", static_cast<unsigned char>(c));
      out += hex.data();
    } else {
      out += c;
    }
  }
  return "'" + out + (name.size() > 200 ? "...'" : "'");
}

/// Checks one entry's raw name; returns it without a folder's trailing '/'.
std::string checked_name(std::string_view raw, bool& folder) {
  const std::string entry = "ZIP entry " + shown(raw);
  if (raw.empty()) bad("zip_bad_name", "a ZIP entry has an empty name");
  for (const char c : raw) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      bad("zip_bad_name", entry + " has a control character in its name");
    }
  }
  if (raw.find('\\') != std::string_view::npos) {
    // "C:\\x", "..\\x" or a Windows folder: none of them is a safe name here.
    bad("zip_bad_name", entry + " has a backslash in its name (ZIP names use '/')");
  }
  if (raw.front() == '/') bad("zip_absolute_path", entry + " is an absolute path");
  if (raw.size() >= 2 && raw[1] == ':' && std::isalpha(static_cast<unsigned char>(raw[0]))) {
    bad("zip_absolute_path", entry + " starts with a drive letter");
  }
  folder = raw.back() == '/';
  std::string_view rest = folder ? raw.substr(0, raw.size() - 1) : raw;
  std::string name(rest);
  while (true) {
    const auto slash = rest.find('/');
    const auto part = rest.substr(0, slash);
    if (part == "..") bad("zip_path_traversal", entry + " climbs out of the ZIP's folder (..)");
    if (part.empty() || part == ".") {
      bad("zip_bad_name", entry + " has an empty or '.' component in its path");
    }
    if (slash == std::string_view::npos) break;
    rest.remove_prefix(slash + 1);
  }
  return name;
}

void check_type(zip_t* archive, zip_uint64_t index, const std::string& name, bool folder) {
  zip_uint8_t system = 0;
  zip_uint32_t attributes = 0;
  if (zip_file_get_external_attributes(archive, index, 0, &system, &attributes) != 0) {
    bad("zip_malformed", "cannot read the attributes of ZIP entry " + shown(name));
  }
  // Only Unix attributes carry a file type (the high 16 bits are st_mode); DOS ones do not.
  if (system != ZIP_OPSYS_UNIX) return;
  const auto mode = static_cast<mode_t>(attributes >> 16);
  if (mode == 0) return;
  if (S_ISLNK(mode)) bad("zip_symlink", "ZIP entry " + shown(name) + " is a symbolic link");
  if (folder ? !S_ISDIR(mode) : !S_ISREG(mode)) {
    bad("zip_special_file", "ZIP entry " + shown(name) + " is neither a regular file nor a folder");
  }
}

Checked open_checked(const std::filesystem::path& path, const ZipLimits& limits) {
  int error = 0;
  // ZIP_CHECKCONS: also compare each local header with the central directory's.
  ZipArchive archive(zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &error));
  // libzip itself refuses a central directory that names an entry twice.
  if (!archive && error == ZIP_ER_EXISTS) {
    bad("zip_duplicate_name", "the ZIP holds two entries of the same name");
  }
  if (!archive) {
    zip_error_t reason;
    zip_error_init_with_code(&reason, error);
    const std::string message = zip_error_strerror(&reason);
    zip_error_fini(&reason);
    bad("zip_malformed", "the upload is not a readable ZIP: " + message);
  }
  const zip_int64_t count = zip_get_num_entries(archive.get(), 0);
  if (count < 0) bad("zip_malformed", "the ZIP's central directory cannot be read");
  if (static_cast<std::uint64_t>(count) > limits.entries) {
    refuse(ServiceErrorCode::unusable_upload, "zip_too_many_entries",
           "the ZIP holds " + std::to_string(count) + " entries, over the limit of " +
               std::to_string(limits.entries) + " (zip_entry_limit)");
  }
  Checked checked{std::move(archive), {}};
  std::set<std::string> names;
  std::set<std::string> folders_needed;
  std::uint64_t total = 0;
  for (zip_int64_t i = 0; i < count; ++i) {
    const auto index = static_cast<zip_uint64_t>(i);
    zip_t* zip = checked.archive.get();
    zip_stat_t stat;
    zip_stat_init(&stat);
    const char* raw = zip_get_name(zip, index, ZIP_FL_ENC_RAW);
    if (raw == nullptr || zip_stat_index(zip, index, ZIP_FL_ENC_RAW, &stat) != 0) {
      bad("zip_malformed", "ZIP entry " + std::to_string(i + 1) + " cannot be read");
    }
    Entry entry;
    entry.index = index;
    entry.name = checked_name(raw, entry.folder);
    entry.size = stat.size;
    entry.skipped = entry.name == "__MACOSX" || entry.name.starts_with("__MACOSX/");
    const std::string quoted = "ZIP entry " + shown(raw);
    if (!names.insert(entry.name).second) bad("zip_duplicate_name", quoted + " comes twice");
    check_type(zip, index, entry.name, entry.folder);
    if (stat.encryption_method != ZIP_EM_NONE) {
      refuse(ServiceErrorCode::unusable_upload, "zip_encrypted", quoted + " is encrypted");
    }
    if (entry.folder && stat.size != 0) bad("zip_bad_name", quoted + " is a folder with data");
    if (!entry.folder && zip_compression_method_supported(stat.comp_method, 0) == 0) {
      refuse(ServiceErrorCode::unusable_upload, "zip_unsupported_method",
             quoted + " uses compression method " + std::to_string(stat.comp_method) +
                 ", which this server cannot unpack (store or deflate it)");
    }
    if (stat.size > kRatioFloorBytes &&
        stat.size / std::max<std::uint64_t>(stat.comp_size, 1) >= limits.ratio) {
      refuse(ServiceErrorCode::unusable_upload, "zip_ratio",
             quoted + " unpacks " + std::to_string(stat.size) + " bytes from " +
                 std::to_string(stat.comp_size) + ", more than " + std::to_string(limits.ratio) +
                 " times (zip_ratio_limit): a zip bomb?");
    }
    total += stat.size;
    if (total > limits.unpacked_bytes) {
      refuse(ServiceErrorCode::upload_too_large, "zip_too_large",
             "the ZIP unpacks to more than " + std::to_string(limits.unpacked_bytes) +
                 " bytes (zip_unpacked_limit_bytes), at " + quoted);
    }
    for (auto slash = entry.name.find('/'); slash != std::string::npos;
         slash = entry.name.find('/', slash + 1)) {
      folders_needed.insert(entry.name.substr(0, slash));
    }
    checked.entries.push_back(std::move(entry));
  }
  for (const auto& entry : checked.entries) {
    if (!entry.folder && folders_needed.contains(entry.name)) {
      bad("zip_duplicate_name",
          "ZIP entry " + shown(entry.name) + " is a file, and other entries need it as a folder");
    }
  }
  return checked;
}

[[noreturn]] void io_fail(const std::string& what, const std::filesystem::path& path) {
  throw IoError(what + " " + path.string() + ": " + std::strerror(errno));
}

/// Inflates one entry into a new file, at most its declared size plus one byte.
void unpack_entry(zip_t* archive, const Entry& entry, const std::filesystem::path& target) {
  const std::string quoted = "ZIP entry " + shown(entry.name);
  ZipEntryReader reader(zip_fopen_index(archive, entry.index, 0));
  if (!reader) bad("zip_malformed", quoted + " cannot be opened: " + zip_strerror(archive));
  UploadFile out(target);
  std::vector<char> buffer(kChunkBytes);
  std::uint64_t got = 0;
  while (got <= entry.size) {
    // Never more than one byte past the declared size: that byte is the proof it lied.
    const auto want = std::min<std::uint64_t>(buffer.size(), entry.size + 1 - got);
    const zip_int64_t n = zip_fread(reader.get(), buffer.data(), want);
    if (n < 0) {
      bad("zip_malformed", quoted + " cannot be unpacked: " + zip_file_strerror(reader.get()));
    }
    if (n == 0) break;
    out.write({buffer.data(), static_cast<std::size_t>(n)});
    got += static_cast<std::uint64_t>(n);
  }
  if (got != entry.size) {
    bad("zip_size_mismatch", quoted + " declares " + std::to_string(entry.size) +
                                 " bytes but unpacks to " +
                                 (got > entry.size ? "more" : std::to_string(got)));
  }
  out.sync_and_close();
  out.keep();
}

}  // namespace

bool starts_like_zip(const std::filesystem::path& file) {
  std::array<char, 4> head{};
  std::ifstream in(file, std::ios::binary);
  in.read(head.data(), head.size());
  return in.gcount() == 4 && std::string_view(head.data(), 4) == std::string_view("PK\3\4", 4);
}

ZipContents check_zip(const std::filesystem::path& zip, const ZipLimits& limits) {
  const Checked checked = open_checked(zip, limits);
  ZipContents contents;
  for (const auto& entry : checked.entries) {
    if (!entry.folder && !entry.skipped) contents.files.push_back(entry.name);
  }
  return contents;
}

void unpack_zip(const std::filesystem::path& zip, const std::filesystem::path& into,
                const ZipLimits& limits) {
  const Checked checked = open_checked(zip, limits);
  if (::mkdir(into.c_str(), 0750) != 0) io_fail("cannot create", into);
  std::set<std::filesystem::path> folders{into};
  for (const auto& entry : checked.entries) {
    if (entry.skipped) continue;
    const auto target = into / entry.name;
    // Each folder on the way is made here, by name: none can be a link (no entry is one).
    std::filesystem::path folder = into;
    const auto parent = entry.folder ? target : target.parent_path();
    for (const auto& part : parent.lexically_relative(into)) {
      if (part == ".") continue;
      folder /= part;
      if (folders.insert(folder).second && ::mkdir(folder.c_str(), 0750) != 0 && errno != EEXIST) {
        io_fail("cannot create", folder);
      }
    }
    if (!entry.folder) unpack_entry(checked.archive.get(), entry, target);
  }
  // Deepest first, so that each folder's own entry in its parent is synced after it.
  for (auto it = folders.rbegin(); it != folders.rend(); ++it) fsync_directory(*it);
}

}  // namespace countershade::server

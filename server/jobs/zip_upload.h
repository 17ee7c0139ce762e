#pragma once
// An uploaded ZIP of a textured scan (the OBJ with its MTL and images, a glTF with its .bin),
// checked entry by entry on its central directory before a byte is unpacked, then unpacked:
// - names: no absolute path ('/', "C:"), no backslash, no "..", "." or empty component, no
//   control character, none twice, no file where another entry needs a folder;
// - types: regular files and folders only (a Unix symlink or device in the external
//   attributes is refused), nothing encrypted, only compression methods libzip reads;
// - sizes: at most `entries` entries, declared unpacked sizes adding up to at most
//   `unpacked_bytes`, and no entry over 1 MiB that inflates more than `ratio` times;
// - while unpacking, no entry yields more (or fewer) bytes than it declares: inflating stops
//   one byte past the declared size, so a lying header cannot fill the disk.
// macOS's __MACOSX/ resource forks are checked like the rest but not unpacked.
// Refusals are ServiceErrors naming the entry: bad_upload (400: zip_malformed,
// zip_path_traversal, zip_absolute_path, zip_bad_name, zip_duplicate_name, zip_symlink,
// zip_special_file, zip_size_mismatch), upload_too_large (413: zip_too_large) or
// unusable_upload (422: zip_too_many_entries, zip_encrypted, zip_unsupported_method,
// zip_ratio); a limit's message names its config field.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace countershade::server {

struct ZipLimits {
  std::size_t entries = 1000;                 // zip_entry_limit
  std::uint64_t unpacked_bytes = 2ull << 30;  // zip_unpacked_limit_bytes
  std::uint64_t ratio = 200;                  // zip_ratio_limit
};

/// The file starts with a ZIP's local header signature, PK\3\4.
bool starts_like_zip(const std::filesystem::path& file);

/// The files a checked ZIP holds: paths inside it, '/'-separated, in the ZIP's order.
struct ZipContents {
  std::vector<std::string> files;
};

/// Opens and checks every entry (throws as above); nothing is written.
ZipContents check_zip(const std::filesystem::path& zip, const ZipLimits& limits);

/// Unpacks a ZIP that check_zip accepted into `into`, which must not exist: every file and
/// folder fsynced. Throws bad_upload zip_size_mismatch or zip_malformed (a CRC error, a
/// truncated entry); the caller removes `into` on failure.
void unpack_zip(const std::filesystem::path& zip, const std::filesystem::path& into,
                const ZipLimits& limits);

}  // namespace countershade::server

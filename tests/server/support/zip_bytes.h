#pragma once
// ZIPs as bytes for the upload tests: made with libzip in memory (names and attributes as
// given, so hostile ones too), read back, and edited where libzip would not write the lie (a
// declared size, the encryption flag).

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace countershade::testing {

struct ZipMember {
  std::string name;  // as stored: "a/b.obj", "../x", "dir/"
  std::string data;
  bool deflate = true;
  std::optional<std::uint32_t> unix_mode =
      std::nullopt;  // st_mode in the external attributes (S_IFLNK | 0777)
};

std::string zip_bytes(const std::vector<ZipMember>& members);
/// Every file entry's name and contents.
std::map<std::string, std::string> unzip_bytes(const std::string& zip);

/// Sets the uncompressed size of the first entry in its local header and the central
/// directory (both, so that the headers agree and only the data contradicts them).
void set_declared_size(std::string& zip, std::uint32_t size);
/// Replaces every occurrence of a name by another of the same length (local and central
/// headers both), for what libzip refuses to write (two entries of one name).
void rename_in_bytes(std::string& zip, const std::string& from, const std::string& to);
/// Sets bit 0 (encrypted) of the first entry's flags in both headers.
void set_encrypted_flag(std::string& zip);

}  // namespace countershade::testing

#include "support/zip_bytes.h"

#include <zip.h>

#include <cstring>
#include <stdexcept>

namespace countershade::testing {
namespace {

void put_u16(std::string& bytes, std::size_t at, std::uint16_t value) {
  bytes.at(at) = static_cast<char>(value & 0xff);
  bytes.at(at + 1) = static_cast<char>(value >> 8);
}
void put_u32(std::string& bytes, std::size_t at, std::uint32_t value) {
  for (int i = 0; i < 4; ++i) bytes.at(at + i) = static_cast<char>((value >> (8 * i)) & 0xff);
}
std::uint16_t get_u16(const std::string& bytes, std::size_t at) {
  return static_cast<std::uint16_t>(static_cast<unsigned char>(bytes.at(at)) |
                                    (static_cast<unsigned char>(bytes.at(at + 1)) << 8));
}

/// The offsets of the first local header and of the first central directory header.
std::pair<std::size_t, std::size_t> first_headers(const std::string& zip) {
  const auto local = zip.find(std::string("PK\3\4", 4));
  const auto central = zip.find(std::string("PK\1\2", 4));
  if (local != 0 || central == std::string::npos) throw std::runtime_error("not a ZIP");
  return {local, central};
}

}  // namespace

std::string zip_bytes(const std::vector<ZipMember>& members) {
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* buffer = zip_source_buffer_create(nullptr, 0, 0, &error);
  zip_t* archive = zip_open_from_source(buffer, ZIP_TRUNCATE, &error);
  if (archive == nullptr) throw std::runtime_error(zip_error_strerror(&error));
  zip_source_keep(buffer);
  for (const auto& member : members) {
    zip_int64_t index = -1;
    if (!member.name.empty() && member.name.back() == '/' && member.data.empty()) {
      index = zip_dir_add(archive, member.name.c_str(), ZIP_FL_ENC_RAW);
    } else {
      // libzip keeps a pointer: the member outlives zip_close below.
      zip_source_t* data = zip_source_buffer(archive, member.data.data(), member.data.size(), 0);
      index = zip_file_add(archive, member.name.c_str(), data, ZIP_FL_ENC_RAW);
      if (index >= 0) {
        zip_set_file_compression(archive, static_cast<zip_uint64_t>(index),
                                 member.deflate ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 9);
      }
    }
    if (index < 0) throw std::runtime_error(zip_strerror(archive));
    if (member.unix_mode) {
      zip_file_set_external_attributes(archive, static_cast<zip_uint64_t>(index), 0, ZIP_OPSYS_UNIX,
                                       *member.unix_mode << 16);
    }
  }
  if (zip_close(archive) != 0) throw std::runtime_error("zip_close failed");
  zip_stat_t stat;
  zip_stat_init(&stat);
  zip_source_stat(buffer, &stat);
  std::string bytes(stat.size, '\0');
  zip_source_open(buffer);
  zip_source_read(buffer, bytes.data(), bytes.size());
  zip_source_close(buffer);
  zip_source_free(buffer);
  return bytes;
}

std::map<std::string, std::string> unzip_bytes(const std::string& zip) {
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* source = zip_source_buffer_create(zip.data(), zip.size(), 0, &error);
  zip_t* archive = zip_open_from_source(source, ZIP_RDONLY, &error);
  if (archive == nullptr) {
    zip_source_free(source);
    throw std::runtime_error(std::string("not a ZIP: ") + zip_error_strerror(&error));
  }
  std::map<std::string, std::string> files;
  for (zip_int64_t i = 0; i < zip_get_num_entries(archive, 0); ++i) {
    zip_stat_t stat;
    zip_stat_index(archive, static_cast<zip_uint64_t>(i), 0, &stat);
    std::string data(stat.size, '\0');
    zip_file_t* file = zip_fopen_index(archive, static_cast<zip_uint64_t>(i), 0);
    if (file == nullptr) throw std::runtime_error("cannot open an entry");
    const auto got = zip_fread(file, data.data(), data.size());
    zip_fclose(file);
    if (got != static_cast<zip_int64_t>(data.size())) throw std::runtime_error("short entry");
    files[stat.name] = std::move(data);
  }
  zip_discard(archive);
  return files;
}

void set_declared_size(std::string& zip, std::uint32_t size) {
  const auto [local, central] = first_headers(zip);
  put_u32(zip, local + 22, size);
  put_u32(zip, central + 24, size);
}

void rename_in_bytes(std::string& zip, const std::string& from, const std::string& to) {
  if (from.size() != to.size()) throw std::invalid_argument("names of different lengths");
  for (auto at = zip.find(from); at != std::string::npos; at = zip.find(from, at + to.size())) {
    zip.replace(at, from.size(), to);
  }
}

void set_encrypted_flag(std::string& zip) {
  const auto [local, central] = first_headers(zip);
  put_u16(zip, local + 6, get_u16(zip, local + 6) | 1);
  put_u16(zip, central + 8, get_u16(zip, central + 8) | 1);
}

}  // namespace countershade::testing

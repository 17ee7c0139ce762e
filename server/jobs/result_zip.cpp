#include "server/jobs/result_zip.h"

#include <vector>

#include "engine/base/atomic_file.h"
#include "engine/base/errors.h"
#include "server/jobs/zip_handle.h"

namespace countershade::server {
namespace {

struct SourceFree {
  void operator()(zip_source_t* source) const { zip_source_free(source); }
};
using ZipSource = std::unique_ptr<zip_source_t, SourceFree>;

[[noreturn]] void fail(const std::filesystem::path& zip, const std::string& what) {
  throw IoError("cannot write " + zip.string() + ": " + what);
}

/// The archive's bytes, once libzip has finished writing it into `buffer`.
std::vector<std::byte> read_all(zip_source_t* buffer, const std::filesystem::path& zip) {
  zip_stat_t stat;
  zip_stat_init(&stat);
  if (zip_source_stat(buffer, &stat) != 0 || zip_source_open(buffer) != 0) {
    fail(zip, zip_error_strerror(zip_source_error(buffer)));
  }
  std::vector<std::byte> bytes(stat.size);
  const zip_int64_t got = zip_source_read(buffer, bytes.data(), bytes.size());
  zip_source_close(buffer);
  if (got < 0 || static_cast<std::uint64_t>(got) != stat.size) {
    fail(zip, "short read of the archive built in memory");
  }
  return bytes;
}

}  // namespace

void write_result_zip(const std::filesystem::path& zip,
                      const std::vector<std::filesystem::path>& files) {
  zip_error_t error;
  zip_error_init(&error);
  ZipSource buffer(zip_source_buffer_create(nullptr, 0, 0, &error));
  if (!buffer) fail(zip, zip_error_strerror(&error));
  ZipArchive archive(zip_open_from_source(buffer.get(), ZIP_TRUNCATE, &error));
  if (!archive) fail(zip, zip_error_strerror(&error));
  // The archive owns a reference from here; ours keeps the bytes past zip_close().
  zip_source_keep(buffer.get());
  for (const auto& file : files) {
    zip_source_t* source = zip_source_file(archive.get(), file.c_str(), 0, -1);
    if (source == nullptr)
      throw IoError("cannot read " + file.string() + ": " + zip_strerror(archive.get()));
    const zip_int64_t index =
        zip_file_add(archive.get(), file.filename().c_str(), source, ZIP_FL_ENC_UTF_8);
    if (index < 0) {
      zip_source_free(source);
      fail(zip, zip_strerror(archive.get()));
    }
    const bool png = file.extension() == ".png";
    zip_set_file_compression(archive.get(), static_cast<zip_uint64_t>(index),
                             png ? ZIP_CM_STORE : ZIP_CM_DEFLATE, 0);
  }
  if (zip_close(archive.get()) != 0) fail(zip, zip_strerror(archive.get()));
  (void)archive.release();  // closed: zip_close() freed it
  AtomicFile out(zip);
  out.write(read_all(buffer.get(), zip));
  out.commit();
}

}  // namespace countershade::server

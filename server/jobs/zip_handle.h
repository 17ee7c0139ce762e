#pragma once
// RAII for libzip's handles: an archive not closed by zip_close() is discarded (a writer's
// half-made file is not written), an entry being read is closed.

#include <zip.h>

#include <memory>

namespace countershade::server {

struct ZipDiscard {
  void operator()(zip_t* archive) const { zip_discard(archive); }
};
using ZipArchive = std::unique_ptr<zip_t, ZipDiscard>;

struct ZipFileClose {
  void operator()(zip_file_t* file) const { zip_fclose(file); }
};
using ZipEntryReader = std::unique_ptr<zip_file_t, ZipFileClose>;

}  // namespace countershade::server

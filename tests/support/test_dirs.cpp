#include "support/test_dirs.h"

#include <fstream>

namespace countershade::testing {

std::filesystem::path TempDirTest::write_file(const std::string& name,
                                              const std::string& contents) const {
  const auto path = dir_ / name;
  std::ofstream(path, std::ios::binary) << contents;
  return path;
}

}  // namespace countershade::testing

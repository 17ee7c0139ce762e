// libFuzzer target: the VRML 2.0 reader on arbitrary bytes (checks in mesh_fuzz.h).

#include "mesh_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return countershade::fuzz::fuzz_mesh_reader(data, size, countershade::MeshFormat::wrl);
}

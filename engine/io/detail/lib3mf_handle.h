#pragma once
// Internal to the 3MF writer (and its tests, which read files back with lib3mf): lib3mf 1.8's
// plain C interface behind RAII. Every object lib3mf hands out (model, mesh object, property
// handler, writer, reader, iterator) is reference counted and must be released once; a Lib3mf
// owns one such reference. check() turns a failed call into IoError with lib3mf's own message.
// Its headers declare Windows-style types (DWORD, BOOL, LPCSTR) at global scope, hence only
// included here, never from a public header.

#include <cstdio>
#include <string>
#include <string_view>
#include <utility>

#include <Model/COM/NMR_DLLInterfaces.h>

#include "engine/base/errors.h"

namespace countershade::detail {

class Lib3mf {
 public:
  Lib3mf() = default;
  ~Lib3mf() { reset(); }
  Lib3mf(Lib3mf&& other) noexcept : handle_(std::exchange(other.handle_, nullptr)) {}
  Lib3mf& operator=(Lib3mf&& other) noexcept {
    if (this != &other) {
      reset();
      handle_ = std::exchange(other.handle_, nullptr);
    }
    return *this;
  }
  Lib3mf(const Lib3mf&) = delete;
  Lib3mf& operator=(const Lib3mf&) = delete;

  NMR::PLib3MFBase* get() const { return handle_; }
  /// For a lib3mf out-parameter: releases what is held and lends the slot.
  NMR::PLib3MFBase** out() {
    reset();
    return &handle_;
  }
  explicit operator bool() const { return handle_ != nullptr; }

 private:
  void reset() {
    if (handle_) NMR::lib3mf_release(handle_);
    handle_ = nullptr;
  }

  NMR::PLib3MFBase* handle_ = nullptr;
};

/// Throws IoError("what: lib3mf error 0x...: message") unless result is LIB3MF_OK. `object` is
/// the instance the call was made on (lib3mf keeps the last error per instance), or null.
inline void check(LIB3MFRESULT result, NMR::PLib3MFBase* object, std::string_view what) {
  if (result == LIB3MF_OK) return;
  DWORD code = 0;
  LPCSTR message = nullptr;
  if (object) NMR::lib3mf_getlasterror(object, &code, &message);
  char hex[16];
  std::snprintf(hex, sizeof hex, "%08x", static_cast<unsigned>(result));
  throw IoError(std::string(what) + ": lib3mf error 0x" + hex +
                (message ? std::string(": ") + message : std::string()));
}

}  // namespace countershade::detail

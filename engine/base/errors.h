#pragma once
// The engine's error hierarchy. Every message names what failed and where (file, line or
// byte offset, parameter key), so that the CLI and the server can pass it on unchanged.
// Layers map these once: CLI exit codes, job states, HTTP statuses.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace countershade {

/// Base of every error the engine throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The input mesh cannot be read or is malformed. Carries the position of the fault.
class MeshFormatError : public Error {
 public:
  struct Location {
    std::string file;                     // as given by the caller
    std::optional<std::uint64_t> line;    // 1-based, text formats
    std::optional<std::uint64_t> offset;  // byte offset, binary formats
  };
  MeshFormatError(Location where, const std::string& what);
  const Location& where() const { return where_; }

 private:
  Location where_;
};

/// An image a textured mesh refers to is missing or cannot be decoded. where() is the file and
/// line that named it (an MTL's map_Kd line, the glTF's "uri" line, a PLY's comment
/// TextureFile); field() says which reference it was ("map_Kd of material 'Skin'").
class TextureImageError : public MeshFormatError {
 public:
  TextureImageError(Location where, std::string image, std::string field, const std::string& why);
  const std::string& image() const { return image_; }
  const std::string& field() const { return field_; }

 private:
  std::string image_, field_;
};

/// The mesh was read but holds nothing to work on: no face is left once the degenerate ones
/// are dropped, it has no vertices, or coordinates that are not finite. Bad input, like a
/// MeshFormatError, but with no position in a file to point at.
class InvalidMeshError : public Error {
 public:
  using Error::Error;
};

/// A file could not be opened, read or written (OS-level failure; message carries errno text).
class IoError : public Error {
 public:
  using Error::Error;
};

/// A parameter is missing, of the wrong type or out of range. key() is the JSON key path.
class ParamError : public Error {
 public:
  ParamError(std::string key, const std::string& what);
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

/// The sized part does not fit the printer's build volume.
class DoesNotFitError : public Error {
 public:
  DoesNotFitError(char axis, double size_mm, double limit_mm);
  char axis() const { return axis_; }
  double size_mm() const { return size_mm_; }
  double limit_mm() const { return limit_mm_; }
  double excess_mm() const { return size_mm_ - limit_mm_; }

 private:
  char axis_;
  double size_mm_, limit_mm_;
};

/// A numerical stage failed (e.g. a solver did not converge). A bug or a pathological mesh.
class SolverError : public Error {
 public:
  using Error::Error;
};

/// A saved report (report.json) lacks a member or holds one of the wrong type. key() is the
/// member's path ("estimate.layers"); the message reads "report: estimate.layers: ...".
class ReportError : public Error {
 public:
  ReportError(std::string key, const std::string& what);
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

/// The run was canceled through its stop token.
class Canceled : public Error {
 public:
  Canceled() : Error("canceled") {}
};

}  // namespace countershade

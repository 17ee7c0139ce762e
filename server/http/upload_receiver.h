#pragma once
// POST /api/v1/jobs without the networking: what the request's headers say (UploadPlan, checked
// before any body byte is read) and the receiver the body's bytes are fed to as they arrive.
// A raw body (application/octet-stream) goes straight to the file; multipart/form-data goes
// through the streaming parser, each of its `file` parts to a file of its own (sanitised) name
// in a folder beside the upload's path, and its small `params`, `sha256` and `main` parts to
// memory. One file part ends as the upload's file; several are a bundle (the folder), whose
// main file job_service.h's create() picks.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <boost/beast/http/empty_body.hpp>
#include <boost/beast/http/message.hpp>
#include <nlohmann/json.hpp>

#include "server/http/multipart_parser.h"
#include "server/http/sha256.h"
#include "server/http/url.h"
#include "server/jobs/upload_file.h"

namespace countershade::server {

struct UploadedFile;

struct UploadPlan {
  bool multipart = false;
  std::string boundary;
  std::string filename;                  // sanitised; multipart may set it later
  std::optional<nlohmann::json> params;  // from ?params= or X-Countershade-Params
  std::optional<std::string> sha256;     // from ?sha256=
  std::optional<std::string> main;       // from ?main=: a bundle's main file
  bool zip_type = false;                 // Content-Type application/zip
  std::optional<std::uint64_t> content_length;
};

/// Checks an upload's headers; throws ApiError 400 (bad params JSON, no length), 413 (over
/// the limit) or 415 (content type).
UploadPlan plan_upload(const boost::beast::http::request<boost::beast::http::empty_body>& header,
                       const Target& target, std::uint64_t upload_limit_bytes);

/// A name safe to show and to keep: the base name only (after the last '/' or '\\'), at most
/// 200 bytes, [A-Za-z0-9._-] kept and every other byte (NUL, ':', non-ASCII) '_', no leading
/// dots; "upload" when nothing is left. It only labels the job: stored files are named by id.
std::string sanitize_filename(std::string_view name);

struct UploadLimits {
  std::size_t small_part_bytes = 64 * 1024;  // params, sha256, main
  std::size_t files = 100;                   // file parts of one request (upload_file_limit)
};

class UploadReceiver {
 public:
  /// A raw body goes to `path`; a multipart one's files to `path` with ".files" for extension.
  UploadReceiver(UploadPlan plan, std::filesystem::path path, UploadLimits limits);
  ~UploadReceiver();
  UploadReceiver(const UploadReceiver&) = delete;
  UploadReceiver& operator=(const UploadReceiver&) = delete;

  /// Throws ApiError 400 for malformed multipart or a file name given twice, 413 past the
  /// file-count limit, IoError for a failed write.
  void feed(std::string_view bytes);
  /// The body is complete: fsyncs every file and their folder. Throws ApiError 400 (no file
  /// part, bad params).
  UploadedFile finish(const std::string& job_id);

  /// Params from the headers or the multipart `params` part; an empty object when none.
  nlohmann::json params() const;
  const std::optional<std::string>& expected_sha256() const { return plan_.sha256; }
  std::uint64_t bytes_received() const { return received_; }
  /// The sanitised name the client gave the file (so far: a multipart part may still name it).
  const std::string& filename() const { return plan_.filename; }

 private:
  struct ReceivedFile {
    std::string name;  // sanitised
    std::unique_ptr<UploadFile> file;
    std::unique_ptr<Sha256> digest;  // not movable itself
    bool zip_type = false;           // sent as application/zip
  };

  void on_part_begin(const PartHeaders& part);
  void on_part_data(std::string_view data);
  void append_small(std::string& text, std::string_view data, const char* field);

  UploadPlan plan_;
  std::filesystem::path path_;
  std::filesystem::path files_dir_;  // multipart only
  std::vector<ReceivedFile> files_;  // a raw body: one, at path_
  std::optional<MultipartParser> multipart_;
  UploadLimits limits_;
  std::uint64_t received_ = 0;
  enum class Part { none, file, params, sha256, main } part_ = Part::none;
  std::string params_text_;
  std::string sha256_text_;
  std::string main_text_;
  bool kept_ = false;
};

}  // namespace countershade::server

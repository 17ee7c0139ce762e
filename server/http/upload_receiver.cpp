#include "server/http/upload_receiver.h"

#include <algorithm>
#include <cctype>
#include <system_error>

#include "server/http/api_error.h"
#include "server/http/client_json.h"
#include "server/jobs/job_service.h"

namespace countershade::server {
namespace {

namespace http = boost::beast::http;

ApiError bad_request(const std::string& code, const std::string& message,
                     const std::string& field) {
  return ApiError(http::status::bad_request, code, message, field);
}

nlohmann::json parse_params(std::string_view text) {
  return parse_client_json(text, "params", "bad_params");
}

bool is_hex_sha256(const std::string& text) {
  return text.size() == 64 && std::all_of(text.begin(), text.end(), [](unsigned char c) {
           return std::isxdigit(c) && !std::isupper(c);
         });
}

std::string lower_copy(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

}  // namespace

std::string sanitize_filename(std::string_view name) {
  const auto slash = name.find_last_of("/\\");
  if (slash != std::string_view::npos) name.remove_prefix(slash + 1);
  std::string out;
  for (const char c : name.substr(0, 200)) {
    const bool safe =
        std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_';
    out += safe ? c : '_';
  }
  // No hidden names, and nothing that reads as "." or "..".
  out.erase(0, out.find_first_not_of('.'));
  if (out.empty()) out = "upload";
  return out;
}

UploadPlan plan_upload(const http::request<http::empty_body>& header, const Target& target,
                       std::uint64_t upload_limit_bytes) {
  UploadPlan plan;
  const std::string content_type(header[http::field::content_type]);
  const std::string media = lower_copy(content_type.substr(0, content_type.find(';')));
  if (media == "multipart/form-data") {
    const auto boundary = multipart_boundary(content_type);
    if (!boundary) {
      throw bad_request("bad_multipart", "multipart/form-data without a valid boundary",
                        "Content-Type");
    }
    plan.multipart = true;
    plan.boundary = *boundary;
  } else if (media == "application/zip" || media == "application/x-zip-compressed") {
    plan.zip_type = true;
  } else if (media != "application/octet-stream") {
    throw ApiError(http::status::unsupported_media_type, "unsupported_media_type",
                   "upload the mesh as application/octet-stream, application/zip or "
                   "multipart/form-data, not '" +
                       content_type + "'",
                   "Content-Type");
  }
  if (header.has_content_length()) {
    const auto length = std::stoull(std::string(header[http::field::content_length]));
    if (length > upload_limit_bytes) {
      throw ApiError(http::status::payload_too_large, "upload_too_large",
                     "the upload is " + std::to_string(length) + " bytes, over the limit of " +
                         std::to_string(upload_limit_bytes),
                     "Content-Length");
    }
    plan.content_length = length;
  } else if (!header.chunked()) {
    throw ApiError(http::status::length_required, "length_required",
                   "send Content-Length or a chunked body", "Content-Length");
  }

  std::string filename;
  if (const auto name = target.get("filename")) {
    filename = *name;
  } else if (const auto disposition = header[http::field::content_disposition];
             !disposition.empty()) {
    filename = header_parameter(disposition, "filename").value_or("");
  }
  plan.filename = sanitize_filename(filename);
  if (const auto params = target.get("params")) {
    plan.params = parse_params(*params);
  } else if (const auto text = header["X-Countershade-Params"]; !text.empty()) {
    plan.params = parse_params(text);
  }
  if (const auto main = target.get("main")) plan.main = *main;
  if (const auto sha = target.get("sha256")) {
    if (!is_hex_sha256(*sha)) {
      throw bad_request("bad_sha256", "sha256 must be 64 lower-case hex digits", "sha256");
    }
    plan.sha256 = *sha;
  }
  return plan;
}

UploadReceiver::UploadReceiver(UploadPlan plan, std::filesystem::path path, UploadLimits limits)
    : plan_(std::move(plan)), path_(std::move(path)), limits_(limits) {
  if (!plan_.multipart) {
    files_.push_back({plan_.filename, std::make_unique<UploadFile>(path_),
                      std::make_unique<Sha256>(), plan_.zip_type});
    return;
  }
  files_dir_ = std::filesystem::path(path_).replace_extension(".files");
  std::filesystem::create_directory(files_dir_);
  multipart_.emplace(plan_.boundary, MultipartCallbacks{
                                         [this](const PartHeaders& part) { on_part_begin(part); },
                                         [this](std::string_view data) { on_part_data(data); },
                                         [this] { part_ = Part::none; },
                                     });
}

UploadReceiver::~UploadReceiver() {
  // The files' own destructors remove them unless kept; the folder goes with what is left.
  files_.clear();
  if (!files_dir_.empty() && !kept_) {
    std::error_code ignored;
    std::filesystem::remove_all(files_dir_, ignored);
  }
}

void UploadReceiver::on_part_begin(const PartHeaders& part) {
  if (part.name == "file") {
    const std::string name = sanitize_filename(part.filename.value_or(""));
    for (const auto& file : files_) {
      if (file.name == name) {
        throw bad_request("duplicate_file",
                          "two file parts are named '" + name +
                              "' (after sanitising: letters, digits, '.', '-' and '_' are kept)",
                          "file");
      }
    }
    if (files_.size() >= limits_.files) {
      throw ApiError(http::status::payload_too_large, "too_many_files",
                     "more than " + std::to_string(limits_.files) +
                         " file parts in one upload (upload_file_limit)",
                     "file");
    }
    const bool zip_type = lower_copy(part.content_type) == "application/zip" ||
                          lower_copy(part.content_type) == "application/x-zip-compressed";
    files_.push_back({name, std::make_unique<UploadFile>(files_dir_ / name),
                      std::make_unique<Sha256>(), zip_type});
    if (files_.size() == 1 && plan_.filename == "upload") plan_.filename = name;
    part_ = Part::file;
  } else if (part.name == "params") {
    part_ = Part::params;
  } else if (part.name == "sha256") {
    part_ = Part::sha256;
  } else if (part.name == "main") {
    part_ = Part::main;
  } else {
    throw bad_request("unknown_field",
                      "unknown form field '" + sanitize_filename(part.name) +
                          "' (expected file, params, sha256, main)",
                      sanitize_filename(part.name));
  }
}

void UploadReceiver::append_small(std::string& text, std::string_view data, const char* field) {
  text.append(data);
  if (text.size() > limits_.small_part_bytes) {
    throw bad_request(std::string(field) == "params" ? "bad_params" : "bad_" + std::string(field),
                      std::string("the ") + field + " part is too large", field);
  }
}

void UploadReceiver::on_part_data(std::string_view data) {
  switch (part_) {
    case Part::file:
      files_.back().file->write(data);
      files_.back().digest->update(data);
      break;
    case Part::params:
      append_small(params_text_, data, "params");
      break;
    case Part::sha256:
      sha256_text_.append(data);
      if (sha256_text_.size() > 128) throw bad_request("bad_sha256", "sha256 too long", "sha256");
      break;
    case Part::main:
      append_small(main_text_, data, "main");
      break;
    case Part::none:
      break;
  }
}

void UploadReceiver::feed(std::string_view bytes) {
  received_ += bytes.size();
  if (!multipart_) {
    files_.front().file->write(bytes);
    files_.front().digest->update(bytes);
    return;
  }
  try {
    multipart_->feed(bytes);
  } catch (const MultipartError& e) {
    throw bad_request("bad_multipart", e.what(), "body");
  }
}

UploadedFile UploadReceiver::finish(const std::string& job_id) {
  if (multipart_) {
    try {
      multipart_->finish();
    } catch (const MultipartError& e) {
      throw bad_request("bad_multipart", e.what(), "body");
    }
    if (files_.empty()) throw bad_request("missing_file", "no 'file' part in the form", "file");
    if (!params_text_.empty()) plan_.params = parse_params(params_text_);
    if (!sha256_text_.empty()) {
      while (!sha256_text_.empty() &&
             std::isspace(static_cast<unsigned char>(sha256_text_.back()))) {
        sha256_text_.pop_back();
      }
      if (!is_hex_sha256(sha256_text_)) {
        throw bad_request("bad_sha256", "sha256 must be 64 lower-case hex digits", "sha256");
      }
      plan_.sha256 = sha256_text_;
    }
    if (!main_text_.empty()) plan_.main = main_text_;
  }
  UploadedFile upload{job_id, path_, "", 0, "", {}, plan_.main, false};
  for (auto& part : files_) {
    if (part.file->size() == 0) {
      throw bad_request("empty_upload",
                        files_.size() == 1 ? std::string("the uploaded file is empty")
                                           : "the uploaded file '" + part.name + "' is empty",
                        "file");
    }
    part.file->sync_and_close();
    upload.size_bytes += part.file->size();
  }
  for (auto& part : files_) {
    part.file->keep();
    if (files_.size() > 1) {
      upload.files.push_back({part.name, part.file->size(), part.digest->hex_digest()});
    }
  }
  if (files_.size() == 1 && multipart_) {
    // One file part is an upload like a raw body: the file, not a folder.
    std::filesystem::rename(files_.front().file->path(), path_);
    std::filesystem::remove(files_dir_);
    files_dir_.clear();
    fsync_directory(path_.parent_path());
  } else if (multipart_) {
    fsync_directory(files_dir_);
    fsync_directory(files_dir_.parent_path());
    upload.path = files_dir_;
  }
  kept_ = true;
  const auto& only = files_.front();
  if (files_.size() == 1) {
    upload.filename = plan_.filename;
    upload.sha256 = files_.front().digest->hex_digest();
    upload.zip_type = only.zip_type;
  }
  return upload;
}

nlohmann::json UploadReceiver::params() const {
  return plan_.params.value_or(nlohmann::json::object());
}

}  // namespace countershade::server

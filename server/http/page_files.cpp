#include "server/http/page_files.h"

#include <array>
#include <cstdio>
#include <system_error>

#include "server/http/api_error.h"

namespace countershade::server {
namespace {

struct PageFile {
  std::string_view pattern;  // as in the route table and openapi.yaml
  std::string_view name;     // in the www dir
  std::string_view content_type;
};

// Every file the page consists of. A new asset needs a line here, in the route table and in
// openapi.yaml (the cross-check test holds the last two together).
constexpr std::array kPageFiles = {
    PageFile{"/", "index.html", "text/html; charset=utf-8"},
    PageFile{"/app.js", "app.js", "text/javascript; charset=utf-8"},
    PageFile{"/api.js", "api.js", "text/javascript; charset=utf-8"},
    PageFile{"/results.js", "results.js", "text/javascript; charset=utf-8"},
    PageFile{"/builds.js", "builds.js", "text/javascript; charset=utf-8"},
    PageFile{"/style.css", "style.css", "text/css; charset=utf-8"},
};

// The page loads only its own scripts and styles; previews come as blob: URLs (fetched with
// the token), and nothing may frame it.
constexpr std::string_view kContentSecurityPolicy =
    "default-src 'self'; img-src 'self' blob: data:; connect-src 'self'; "
    "frame-ancestors 'none'; base-uri 'none'; form-action 'none'";

const PageFile* find_page_file(std::string_view pattern) {
  for (const auto& file : kPageFiles) {
    if (file.pattern == pattern) return &file;
  }
  return nullptr;
}

bool has_index(const std::filesystem::path& dir) {
  std::error_code ec;
  return std::filesystem::is_regular_file(dir / "index.html", ec);
}

std::filesystem::path binary_dir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : exe.parent_path();
}

// Size and modification time: changes whenever the file is replaced or edited.
std::string etag_of(const std::filesystem::path& file) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(file, ec);
  if (ec) return {};
  const auto mtime = std::filesystem::last_write_time(file, ec);
  if (ec) return {};
  char tag[48];
  std::snprintf(tag, sizeof tag, "\"%llx-%llx\"", static_cast<unsigned long long>(size),
                static_cast<unsigned long long>(mtime.time_since_epoch().count()));
  return tag;
}

void set_page_headers(http::response_header<>& header, const PageFile& file,
                      const std::string& etag) {
  header.set(http::field::content_type, file.content_type);
  // Revalidate every time: a reload after an update never runs stale JavaScript, and an
  // unchanged file costs a 304.
  header.set(http::field::cache_control, "no-cache");
  if (!etag.empty()) header.set(http::field::etag, etag);
  header.set("X-Content-Type-Options", "nosniff");
  if (file.name.ends_with(".html")) {
    header.set("Content-Security-Policy", kContentSecurityPolicy);
    header.set("Referrer-Policy", "no-referrer");
  }
}

}  // namespace

bool is_page_route(std::string_view pattern) {
  return find_page_file(pattern) != nullptr;
}

std::filesystem::path default_www_dir() {
  const auto installed = binary_dir() / ".." / "share" / "countershade" / "www";
  if (has_index(installed)) return installed.lexically_normal();
  std::filesystem::path source = COUNTERSHADE_WWW_SOURCE_DIR;
  if (has_index(source)) return source;
  return {};
}

RouteResult serve_page_file(const std::filesystem::path& www_dir, std::string_view pattern,
                            const http::request<http::string_body>& request) {
  const auto* file = find_page_file(pattern);
  if (!file)
    throw ApiError(http::status::not_found, "not_found", "no page file " + std::string(pattern));
  static const auto fallback = default_www_dir();
  const auto& dir = www_dir.empty() ? fallback : www_dir;
  if (dir.empty()) {
    throw ApiError(http::status::not_found, "not_found",
                   "the web page's files were not found: set www_dir in the config");
  }
  const auto path = dir / file->name;
  const auto etag = etag_of(path);
  if (!etag.empty() && request[http::field::if_none_match] == etag) {
    StringResponse response{http::status::not_modified, request.version()};
    set_page_headers(response.base(), *file, etag);
    response.keep_alive(request.keep_alive());
    return response;  // no Content-Length: a 304 has no body, and 0 would misstate the file
  }
  FileResponse response{http::status::ok, request.version()};
  boost::beast::error_code ec;
  response.body().open(path.c_str(), boost::beast::file_mode::scan, ec);
  if (ec) {
    throw ApiError(http::status::not_found, "not_found",
                   std::string(file->name) + " is missing from " + dir.string());
  }
  set_page_headers(response.base(), *file, etag);
  response.keep_alive(request.keep_alive());
  response.prepare_payload();
  return response;
}

}  // namespace countershade::server

#pragma once
// The lab's web page (server/www: HTML, CSS and JavaScript, no build step), served at "/" and a
// fixed list of asset paths. The URL never names a file: each route maps to a file name from
// the table in page_files.cpp, so no request can reach outside the www dir, whatever it
// encodes ("/../", "%2e%2e", NUL). Files are read per request (an edit shows on reload) and
// revalidated by ETag.

#include <filesystem>
#include <string_view>

#include <boost/beast/http.hpp>

#include "server/http/router.h"

namespace countershade::server {

/// True for the route patterns of the page ("/", "/app.js", ...).
bool is_page_route(std::string_view pattern);

/// Where the page's files are when the config names no www_dir: the installed copy
/// (<binary>/../share/countershade/www), else the source tree's server/www. Empty when neither
/// holds an index.html.
std::filesystem::path default_www_dir();

/// The file of a page route, with its Content-Type and cache headers, or 304 when the
/// request's If-None-Match names the current version. Throws ApiError 404 when it is missing.
/// www_dir empty: default_www_dir().
RouteResult serve_page_file(const std::filesystem::path& www_dir, std::string_view pattern,
                            const http::request<http::string_body>& request);

}  // namespace countershade::server

#include "server/http/preview_route.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <memory>
#include <string_view>

#include "engine/preview/preview.h"
#include "server/http/error_mapping.h"

namespace countershade::server {
namespace {

constexpr std::array<std::string_view, 4> kKinds = {"plain", "enhanced", "opaque", "color"};
constexpr std::array<std::string_view, 5> kViews = {"front", "back", "left", "right", "top"};

template <std::size_t N>
std::string one_of(const Target& target, const std::string& field,
                   const std::array<std::string_view, N>& allowed, std::string fallback) {
  const auto value = target.get(field);
  if (!value) return fallback;
  if (std::find(allowed.begin(), allowed.end(), *value) != allowed.end()) return *value;
  std::string list;
  for (const auto name : allowed) list += std::string(list.empty() ? "" : ", ") + std::string(name);
  throw ApiError(http::status::bad_request, "bad_" + field,
                 field + " must be one of " + list + ", got '" + *value + "'", field);
}

int size_from(const Target& target) {
  const auto value = target.get("size");
  if (!value) return PreviewRequest{}.size_px;
  int size = 0;
  const auto [end, ec] = std::from_chars(value->data(), value->data() + value->size(), size);
  if (ec != std::errc() || end != value->data() + value->size() ||
      size < PreviewOptions::kMinSizePx || size > PreviewOptions::kMaxSizePx) {
    throw ApiError(http::status::bad_request, "bad_size",
                   "size must be a whole number of pixels from " +
                       std::to_string(PreviewOptions::kMinSizePx) + " to " +
                       std::to_string(PreviewOptions::kMaxSizePx) + ", got '" + *value + "'",
                   "size");
  }
  return size;
}

FileResponse png_response(const std::filesystem::path& png, unsigned version, bool keep_alive) {
  FileResponse response{http::status::ok, version};
  boost::beast::error_code ec;
  response.body().open(png.c_str(), boost::beast::file_mode::scan, ec);
  if (ec)
    throw ApiError(http::status::not_found, "not_found",
                   png.filename().string() + ": " + ec.message());
  response.set(http::field::content_type, "image/png");
  // A job's pictures never change once made; the token may, so only the client keeps them.
  response.set(http::field::cache_control, "private, max-age=86400");
  response.keep_alive(keep_alive);
  response.prepare_payload();
  return response;
}

}  // namespace

PreviewRequest preview_request_from(const Target& target) {
  const PreviewRequest defaults;
  return {one_of(target, "kind", kKinds, defaults.kind),
          one_of(target, "view", kViews, defaults.view), size_from(target)};
}

RouteResult preview_route(PreviewService& previews, const Router& router, const std::string& id,
                          const Target& target, unsigned version, bool keep_alive) {
  const PreviewRequest request = preview_request_from(target);
  const auto where = previews.locate(id, request);
  if (where.cached) return png_response(where.png, version, keep_alive);
  return DeferredResponse{[&previews, &router, where, request, version,
                           keep_alive](DeferredResponse::Reply reply) {
    previews.render(
        where, request,
        [&router, version, keep_alive, reply = std::move(reply)](PreviewService::Outcome outcome) {
          try {
            if (const auto* error = std::get_if<ServiceError>(&outcome)) throw to_api_error(*error);
            reply(png_response(std::get<std::filesystem::path>(outcome), version, keep_alive));
          } catch (const ApiError& error) {
            reply(router.error_response(error, version, keep_alive));
          }
        });
  }};
}

}  // namespace countershade::server

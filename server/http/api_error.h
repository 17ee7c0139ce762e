#pragma once
// An error answered to a client: the HTTP status and the API's error document. Handlers throw
// it; the router turns it into a response in one place. Message and field are made valid
// UTF-8 here, since they often quote what the client sent.

#include <optional>
#include <stdexcept>
#include <string>

#include <boost/beast/http/status.hpp>

#include "api/error_body.h"
#include "server/utf8.h"

namespace countershade::server {

class ApiError : public std::runtime_error {
 public:
  ApiError(boost::beast::http::status status, std::string code, const std::string& message,
           std::optional<std::string> field = std::nullopt)
      : std::runtime_error(valid_utf8(message)),
        status_(status),
        body_{std::move(code), what(),
              field ? std::optional<std::string>(valid_utf8(*field)) : std::nullopt} {}

  boost::beast::http::status status() const { return status_; }
  const api::ErrorBody& body() const { return body_; }

 private:
  boost::beast::http::status status_;
  api::ErrorBody body_;
};

}  // namespace countershade::server

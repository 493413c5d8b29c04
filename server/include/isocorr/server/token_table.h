// Client tokens for the daemon: a file of "NAME TOKEN" lines ('#' comments). Every call but the
// health check must carry "authorization: Bearer TOKEN"; NAME becomes the owner of what the
// call creates.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "isocorr/util/status.h"

namespace isocorr::server {

class TokenTable {
 public:
  // Names are [A-Za-z0-9_.-]{1,64}, tokens at least 16 printable characters without spaces,
  // both unique. kInvalidArgument naming the line otherwise; kNotFound for a missing file.
  static Result<TokenTable> load(const std::filesystem::path& path);

  // The client name for an "authorization" header value ("Bearer TOKEN"); compared in
  // constant time. nullopt when unknown or malformed.
  std::optional<std::string> client_of(std::string_view authorization) const;
  std::size_t size() const { return clients_.size(); }

 private:
  std::map<std::string, std::string> clients_;  // token -> name
};

}  // namespace isocorr::server

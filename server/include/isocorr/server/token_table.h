// Client tokens for the daemon: a file of "NAME TOKEN [WEIGHT]" lines ('#' comments). Every call
// but the health check must carry "authorization: Bearer TOKEN"; NAME becomes the owner of what
// the call creates. WEIGHT (default 1) is the client's fair share of the workers within a
// priority (fair_share.h): weight 2 is served twice as often as weight 1 while both wait.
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
  // both unique, weights numbers in [0.01, 1000]. kInvalidArgument naming the line otherwise;
  // kNotFound for a missing file.
  static Result<TokenTable> load(const std::filesystem::path& path);

  // The client name for an "authorization" header value ("Bearer TOKEN"); compared in
  // constant time. nullopt when unknown or malformed.
  std::optional<std::string> client_of(std::string_view authorization) const;
  std::size_t size() const { return clients_.size(); }
  // The weights given on the file's lines, by client name (clients without one are absent).
  const std::map<std::string, double>& weights() const { return weights_; }

 private:
  std::map<std::string, std::string> clients_;  // token -> name
  std::map<std::string, double> weights_;       // name -> weight, where a line gave one
};

}  // namespace isocorr::server

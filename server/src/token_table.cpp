#include "isocorr/server/token_table.h"

#include <openssl/crypto.h>

#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

namespace isocorr::server {

Result<TokenTable> TokenTable::load(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return Error{ErrorCode::kNotFound, path.string() + ": cannot read the token file"};
  TokenTable table;
  std::set<std::string> names;
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream words(line);
    std::string name, token, weight, extra;
    if (!(words >> name)) continue;
    const std::string at = path.string() + ":" + std::to_string(number);
    if (!(words >> token) || ((words >> weight) && (words >> extra))) {
      return invalid_argument(at + ": expected 'NAME TOKEN' or 'NAME TOKEN WEIGHT'");
    }
    if (!weight.empty()) {
      char* end = nullptr;
      const double w = std::strtod(weight.c_str(), &end);
      if (end != weight.c_str() + weight.size() || !(w >= 0.01 && w <= 1000)) {
        return invalid_argument(at + ": the weight '" + weight.substr(0, 32) + "' is not a number from 0.01 to 1000");
      }
      table.weights_[name] = w;
    }
    if (name.size() > 64 || name.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_.-") !=
                                std::string::npos) {
      return invalid_argument(at + ": client names are letters, digits, '_', '.', '-' (at most 64)");
    }
    if (token.size() < 16) return invalid_argument(at + ": tokens must have at least 16 characters");
    if (!names.insert(name).second) return invalid_argument(at + ": client '" + name + "' appears twice");
    if (!table.clients_.emplace(token, name).second) return invalid_argument(at + ": a token appears twice");
  }
  if (table.clients_.empty()) return invalid_argument(path.string() + ": no clients");
  return table;
}

std::optional<std::string> TokenTable::client_of(std::string_view authorization) const {
  constexpr std::string_view kBearer = "Bearer ";
  if (authorization.substr(0, kBearer.size()) != kBearer) return std::nullopt;
  const std::string_view token = authorization.substr(kBearer.size());
  // Every entry is compared, equal lengths in constant time, so timing says nothing.
  std::optional<std::string> found;
  for (const auto& [known, name] : clients_) {
    if (known.size() == token.size() && CRYPTO_memcmp(known.data(), token.data(), token.size()) == 0) found = name;
  }
  return found;
}

}  // namespace isocorr::server

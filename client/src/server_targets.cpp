#include "server_targets.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>

#include <algorithm>
#include <random>

namespace isocorr::cli {
namespace {

// "HOST:PORT" or "[V6]:PORT" split; false without a numeric port.
bool split_host_port(const std::string& s, std::string* host, std::string* port) {
  const auto colon = s.rfind(':');
  if (colon == std::string::npos || colon + 1 == s.size()) return false;
  *port = s.substr(colon + 1);
  if (port->find_first_not_of("0123456789") != std::string::npos || port->size() > 5) return false;
  *host = s.substr(0, colon);
  if (host->size() >= 2 && host->front() == '[' && host->back() == ']') *host = host->substr(1, host->size() - 2);
  return !host->empty();
}

bool is_ipv4(const std::string& host) {
  in_addr a{};
  return inet_pton(AF_INET, host.c_str(), &a) == 1;
}

bool is_ipv6(const std::string& host) {
  in6_addr a{};
  return inet_pton(AF_INET6, host.c_str(), &a) == 1;
}

// A host name's address (IPv4 preferred, as servers usually listen there), by the system's
// resolver; "" when it has none.
std::string resolve(const std::string& host, bool* v6) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (getaddrinfo(host.c_str(), nullptr, &hints, &found) != 0 || !found) return "";
  std::string v4_text, v6_text;
  for (const addrinfo* a = found; a; a = a->ai_next) {
    char text[INET6_ADDRSTRLEN] = {};
    if (a->ai_family == AF_INET && v4_text.empty()) {
      inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(a->ai_addr)->sin_addr, text, sizeof text);
      v4_text = text;
    } else if (a->ai_family == AF_INET6 && v6_text.empty()) {
      inet_ntop(AF_INET6, &reinterpret_cast<const sockaddr_in6*>(a->ai_addr)->sin6_addr, text, sizeof text);
      v6_text = text;
    }
  }
  freeaddrinfo(found);
  *v6 = v4_text.empty();
  return v4_text.empty() ? v6_text : v4_text;
}

}  // namespace

Result<ServerTargets> parse_server_targets(const std::string& spec) {
  ServerTargets t;
  if (spec.empty()) return invalid_argument("--server is empty");
  if (spec.rfind("dns:", 0) == 0) {
    // dns:///HOST:PORT or dns://AUTHORITY/HOST:PORT
    std::string rest = spec.substr(4);
    if (rest.rfind("//", 0) == 0) {
      const auto slash = rest.find('/', 2);
      if (slash == std::string::npos) return invalid_argument("--server " + spec + ": expected dns:///NAME:PORT");
      rest = rest.substr(slash + 1);
    }
    std::string host, port;
    if (!split_host_port(rest, &host, &port)) {
      return invalid_argument("--server " + spec + ": expected dns:///NAME:PORT (the port is needed)");
    }
    t.balanced = spec;
    t.dns_host = host;
    t.dns_port = port;
    return t;
  }
  if (spec.find("://") != std::string::npos || spec.rfind("unix:", 0) == 0 || spec.rfind("ipv4:", 0) == 0 ||
      spec.rfind("ipv6:", 0) == 0) {
    t.balanced = spec;  // another gRPC target URI: used as it is, as one server
    t.each.push_back(spec);
    return t;
  }
  std::vector<std::string> parts;
  for (std::size_t at = 0;;) {
    const auto comma = spec.find(',', at);
    parts.push_back(spec.substr(at, comma == std::string::npos ? std::string::npos : comma - at));
    if (comma == std::string::npos) break;
    at = comma + 1;
  }
  if (parts.size() == 1) {
    t.balanced = spec;
    t.each.push_back(spec);
    return t;
  }
  // gRPC's ipv4:/ipv6: targets take numeric addresses: names in the list are resolved once here.
  bool v4 = true, v6 = true;
  std::vector<std::string> numeric;
  for (const auto& p : parts) {
    std::string host, port;
    if (p.empty()) return invalid_argument("--server " + spec + ": an empty address in the list");
    if (!split_host_port(p, &host, &port)) return invalid_argument("--server: '" + p + "' is not HOST:PORT");
    bool is6 = is_ipv6(host);
    std::string address = host;
    if (!is_ipv4(host) && !is6) {
      address = resolve(host, &is6);
      if (address.empty()) return Error{ErrorCode::kIo, "--server: cannot resolve the host name '" + host + "'"};
    }
    v4 = v4 && !is6;
    v6 = v6 && is6;
    numeric.push_back(is6 ? "[" + address + "]:" + port : address + ":" + port);
    t.each.push_back(p);
  }
  if (!v4 && !v6) {
    return invalid_argument("--server: the servers of a list must all be IPv4 or all IPv6 (for a name that "
                            "stands for several, use dns:///NAME:PORT)");
  }
  std::string joined;
  // round_robin sends the first calls to whichever server connects first, in practice the first
  // listed: a one-shot client (one job per process) would always start there. The balanced
  // channel gets the list in an order of its own per process; `each` keeps the given order.
  std::vector<std::string> order = numeric;
  std::shuffle(order.begin(), order.end(), std::mt19937(std::random_device{}()));
  joined.clear();
  for (const auto& p : order) joined += (joined.empty() ? "" : ",") + p;
  t.balanced = (v4 ? "ipv4:" : "ipv6:") + joined;
  return t;
}

std::string server_id_of_job(const std::string& job_id) {
  const auto dash = job_id.rfind('-');
  return dash == std::string::npos ? std::string() : job_id.substr(0, dash);
}

}  // namespace isocorr::cli

// Where the servers are: what --server says, as gRPC targets. One server (HOST:PORT), a list of
// servers (HOST:PORT,HOST:PORT,...; names are resolved once, as gRPC's ipv4:/ipv6: targets need
// numbers), or any gRPC target URI, in particular dns:///NAME:PORT for a name that resolves to
// several servers.
#pragma once

#include <string>
#include <vector>

#include "isocorr/util/status.h"

namespace isocorr::cli {

struct ServerTargets {
  std::string balanced;           // one channel over every server (round_robin spreads calls)
  std::vector<std::string> each;  // a list's servers, a target each (to find a job's server)
  // dns:///HOST:PORT: a job of server S is reached at dns:///S.HOST:PORT (the pods of a
  // Kubernetes StatefulSet behind a headless Service are POD.SERVICE).
  std::string dns_host, dns_port;
  bool several() const { return each.size() > 1 || !dns_host.empty(); }
};

// Parses --server. kInvalidArgument naming the problem (an empty entry, a missing port, IPv4 and
// IPv6 mixed), kIo for a name that does not resolve. O(length) plus one lookup per name.
Result<ServerTargets> parse_server_targets(const std::string& spec);

// The server id a job id starts with ("<server_id>-<hex>"), or "" when it has no '-'. O(length).
std::string server_id_of_job(const std::string& job_id);

}  // namespace isocorr::cli

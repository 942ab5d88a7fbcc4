// chaindyn/api/http/trusted_proxies.hpp — who the client is behind a reverse proxy
// (--trusted-proxies): the per-client shares (results, uploads) count a client by its API key,
// else by its address; behind nginx every connection comes from nginx, so the address is the
// one nginx appends to X-Forwarded-For, believed only when the connection comes from a proxy
// named here (anyone else could write any X-Forwarded-For).
//
// Each proxy appends the address it received the request from, so the list reads
// client, proxy1, proxy2, ... left to right. The client is the rightmost entry that is not itself
// a trusted proxy: entries left of it were written by whoever sent the request and prove nothing.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace chaindyn::api {

class TrustedProxies {
 public:
  // `list`: comma-separated IPv4/IPv6 addresses or CIDR blocks ("127.0.0.1, 10.0.0.0/8,
  // fd00::/8"); empty: none. Throws std::invalid_argument naming the first bad entry.
  static TrustedProxies Parse(const std::string& list);

  bool empty() const { return blocks_.empty(); }
  bool Contains(const std::string& address) const;
  // The client's address for a connection from `peer` carrying `forwarded_for` (every
  // X-Forwarded-For value, joined by commas in the order received): `peer` unless it is a
  // trusted proxy; then the rightmost entry that is not one (an entry that is not an address
  // stops the walk: the one right of it, a trusted proxy, is the client then).
  std::string ClientOf(const std::string& peer, const std::string& forwarded_for) const;

 private:
  struct Block {
    bool v6 = false;
    std::array<std::uint8_t, 16> bytes{};
    int prefix = 0;  // bits that must match
  };
  std::vector<Block> blocks_;
};

}  // namespace chaindyn::api

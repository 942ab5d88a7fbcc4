#include "api/http/trusted_proxies.hpp"

#include <arpa/inet.h>

#include <stdexcept>

namespace chaindyn::api {
namespace {

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

std::vector<std::string> SplitCommas(const std::string& list) {
  std::vector<std::string> out;
  std::size_t at = 0;
  for (;;) {
    const std::size_t comma = list.find(',', at);
    out.push_back(Trim(list.substr(at, comma == std::string::npos ? std::string::npos : comma - at)));
    if (comma == std::string::npos) return out;
    at = comma + 1;
  }
}

// An address in network byte order (IPv4 in the first 4 bytes); false if `text` is not one.
bool ParseAddress(const std::string& text, bool& v6, std::array<std::uint8_t, 16>& bytes) {
  bytes.fill(0);
  v6 = text.find(':') != std::string::npos;
  return inet_pton(v6 ? AF_INET6 : AF_INET, text.c_str(), bytes.data()) == 1;
}

}  // namespace

TrustedProxies TrustedProxies::Parse(const std::string& list) {
  TrustedProxies t;
  if (Trim(list).empty()) return t;
  for (const std::string& entry : SplitCommas(list)) {
    const std::size_t slash = entry.find('/');
    Block b;
    if (!ParseAddress(entry.substr(0, slash), b.v6, b.bytes))
      throw std::invalid_argument("trusted-proxies: '" + entry + "' is not an IP address or CIDR block");
    const int bits = b.v6 ? 128 : 32;
    b.prefix = bits;
    if (slash != std::string::npos) {
      const std::string p = entry.substr(slash + 1);
      if (p.empty() || p.size() > 3 || p.find_first_not_of("0123456789") != std::string::npos || std::stoi(p) > bits)
        throw std::invalid_argument("trusted-proxies: '" + entry + "' has a prefix length outside 0.." + std::to_string(bits));
      b.prefix = std::stoi(p);
    }
    t.blocks_.push_back(b);
  }
  return t;
}

bool TrustedProxies::Contains(const std::string& address) const {
  bool v6 = false;
  std::array<std::uint8_t, 16> a{};
  if (!ParseAddress(address, v6, a)) return false;
  for (const Block& b : blocks_) {
    if (b.v6 != v6) continue;
    bool match = true;
    for (int bit = 0; bit < b.prefix && match; bit += 8) {
      const int n = std::min(8, b.prefix - bit);
      const std::uint8_t mask = static_cast<std::uint8_t>(0xFF << (8 - n));
      match = ((a[bit / 8] ^ b.bytes[bit / 8]) & mask) == 0;
    }
    if (match) return true;
  }
  return false;
}

std::string TrustedProxies::ClientOf(const std::string& peer, const std::string& forwarded_for) const {
  if (!Contains(peer) || Trim(forwarded_for).empty()) return peer;
  std::string client = peer;
  const std::vector<std::string> hops = SplitCommas(forwarded_for);
  for (auto it = hops.rbegin(); it != hops.rend(); ++it) {
    bool v6 = false;
    std::array<std::uint8_t, 16> bytes{};
    if (!ParseAddress(*it, v6, bytes)) return client;
    client = *it;
    if (!Contains(*it)) return client;
  }
  return client;
}

}  // namespace chaindyn::api

// chaindyn/api/http/api_keys.cpp
#include "api/http/api_keys.hpp"

#include <cstdint>
#include <set>
#include <stdexcept>

#include "api/storage/atomic_file.hpp"

namespace chaindyn::api {

namespace {

bool Printable(char c) { return static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f; }

std::string Trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t");
  return std::string(s.substr(first, last - first + 1));
}

// Equal strings in time that depends only on the lengths.
bool ConstantTimeEquals(std::string_view a, std::string_view b) {
  const std::size_t n = std::max(a.size(), b.size());
  unsigned diff = a.size() != b.size() ? 1u : 0u;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff |= static_cast<unsigned>(x ^ y);
  }
  return diff == 0;
}

}  // namespace

std::string DefaultKeyName(std::string_view key) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a 64 offset basis
  for (const char c : key) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;  // FNV prime
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "key-";
  for (int shift = 60; shift >= 0; shift -= 4) out += kHex[(h >> shift) & 15];
  return out;
}

std::vector<ApiKey> ParseApiKeys(std::string_view text, const std::string& source) {
  std::vector<ApiKey> keys;
  std::set<std::string> seen;
  int line_no = 0;
  for (std::size_t start = 0; start < text.size();) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    auto fail = [&](const std::string& why) {
      throw std::runtime_error(source + ": line " + std::to_string(line_no) + ": " + why);
    };
    for (const char c : line)
      if (!Printable(c) && c != '\t') fail("a control or non-ASCII byte (keys and names are printable ASCII)");
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    const std::size_t gap = trimmed.find_first_of(" \t");
    ApiKey k;
    k.key = trimmed.substr(0, gap);
    k.name = gap == std::string::npos ? std::string() : Trim(std::string_view(trimmed).substr(gap));
    if (k.key.size() < 8) fail("the key has " + std::to_string(k.key.size()) + " characters; at least 8 are needed");
    if (k.name.empty()) k.name = DefaultKeyName(k.key);
    if (k.name.size() > 128) fail("the name has more than 128 characters");
    if (!seen.insert(k.key).second) fail("this key is also on an earlier line");
    keys.push_back(std::move(k));
  }
  if (keys.empty()) throw std::runtime_error(source + ": no keys (one key per line, optionally a name after it)");
  return keys;
}

std::vector<ApiKey> ReadApiKeys(const std::filesystem::path& file) {
  std::string text;
  if (!ReadFile(file, text)) throw std::runtime_error("--api-keys " + file.string() + ": cannot be read");
  return ParseApiKeys(text, "--api-keys " + file.string());
}

std::optional<std::string> MatchApiKey(const std::vector<ApiKey>& keys, std::string_view given) {
  std::optional<std::string> name;
  for (const ApiKey& k : keys)  // every key is compared: the time does not tell which matched
    if (ConstantTimeEquals(k.key, given) && !name) name = k.name;
  return name;
}

}  // namespace chaindyn::api

// chaindyn/api/http/api_keys.hpp — the API keys a server accepts (--api-key, --api-keys FILE) and
// the name each one's work is attributed to (results, uploads, their per-client shares).
//
// The file: one key per line, optionally followed by whitespace and the key's name (the rest
// of the line); `#` starts a comment line; blank lines are skipped. Several keys may share a
// name (they then share one share). A key without a name is attributed to "key-" and 16 hex
// digits of a hash of it (FNV-1a 64), so the key itself is never written to disk. A key is
// printable ASCII without spaces; a name printable ASCII; the same key twice is an error.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace chaindyn::api {

struct ApiKey {
  std::string key, name;
};

// The keys of a file's text; throws std::runtime_error "<source>: line N: why".
std::vector<ApiKey> ParseApiKeys(std::string_view text, const std::string& source);
// The keys of FILE (--api-keys); throws std::runtime_error naming the file (and the line).
std::vector<ApiKey> ReadApiKeys(const std::filesystem::path& file);

// The name of `given` among `keys`, compared in constant time per key (the time depends on the
// number of keys and the lengths, not on how many bytes match); nullopt if none matches.
std::optional<std::string> MatchApiKey(const std::vector<ApiKey>& keys, std::string_view given);

// "key-" + 16 hex digits of FNV-1a 64 of the key: the name of a key given without one.
std::string DefaultKeyName(std::string_view key);

}  // namespace chaindyn::api

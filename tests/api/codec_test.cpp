// The wire formats: our decoders against nlohmann's encoders (an independent implementation),
// our writer against nlohmann's parser, and hostile inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "api/value.hpp"
#include "api/writer.hpp"

namespace chaindyn::api {
namespace {

using nlohmann::json;

// Value tree -> nlohmann tree, to compare with what nlohmann itself decodes.
json ToJson(const Value& v) {
  switch (v.kind) {
    case Kind::kNull: return nullptr;
    case Kind::kBool: return v.boolean;
    case Kind::kNumber: return v.number;
    case Kind::kString: return std::string(v.str());
    case Kind::kArray: {
      json a = json::array();
      for (std::uint32_t i = 0; i < v.size; ++i) a.push_back(ToJson(v[i]));
      return a;
    }
    case Kind::kObject: {
      json o = json::object();
      for (std::uint32_t i = 0; i < v.size; ++i) o[std::string(v.members()[i].key)] = ToJson(v.members()[i].value);
      return o;
    }
  }
  return nullptr;
}

// nlohmann keeps integers as integers; compare as doubles.
json Doubles(const json& j) {
  if (j.is_number()) return j.get<double>();
  if (j.is_array()) {
    json a = json::array();
    for (const auto& e : j) a.push_back(Doubles(e));
    return a;
  }
  if (j.is_object()) {
    json o = json::object();
    for (auto it = j.begin(); it != j.end(); ++it) o[it.key()] = Doubles(it.value());
    return o;
  }
  return j;
}

json Sample() {
  std::mt19937 rng(5);
  std::normal_distribution<double> N(0, 1e3);
  json states = json::array();
  for (int i = 0; i < 20; ++i) states.push_back({{"q", {N(rng), N(rng), 1e-300, -0.0}}, {"i", i}});
  return {{"robot", "ur5"}, {"unicode", "caf\u00e9 \u2713 \"q\"\n\\"}, {"flag", true}, {"none", nullptr},
          {"big", 9007199254740992.0}, {"neg", -123456789}, {"states", states}};
}

TEST(Codec, JsonMatchesNlohmann) {
  const json j = Sample();
  const std::string text = j.dump();
  const Document d = Document::Parse(text, Format::kJson);
  EXPECT_EQ(ToJson(d.root()), Doubles(j));
}

TEST(Codec, CborAndMsgpackMatchNlohmann) {
  const json j = Sample();
  const auto cbor = json::to_cbor(j);
  const std::string c(cbor.begin(), cbor.end());
  EXPECT_EQ(ToJson(Document::Parse(c, Format::kCbor).root()), Doubles(j));
  const auto mp = json::to_msgpack(j);
  const std::string m(mp.begin(), mp.end());
  EXPECT_EQ(ToJson(Document::Parse(m, Format::kMsgpack).root()), Doubles(j));
}

TEST(Codec, WriterOutputParsesBackExactly) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> U(-1e6, 1e6);
  std::vector<double> xs(1000);
  for (auto& x : xs) x = U(rng) * std::pow(10.0, static_cast<int>(rng() % 40) - 20);
  xs[0] = 0.1;
  xs[1] = std::numeric_limits<double>::denorm_min();
  xs[2] = std::numeric_limits<double>::max();
  for (Format f : {Format::kJson, Format::kCbor, Format::kMsgpack}) {
    Writer w(f);
    w.BeginObject();
    w.Key("xs");
    w.Numbers(xs.data(), xs.size());
    w.Member("s", "a\"b\\c\n\x01");
    w.MemberInt("i", -42);
    w.MemberBool("b", false);
    w.Key("nested");
    w.BeginArray();
    w.BeginObject();
    w.End();
    w.Null();
    w.End();
    w.End();
    const std::string out = w.Take();
    json j;
    if (f == Format::kJson) j = json::parse(out);
    else if (f == Format::kCbor) j = json::from_cbor(out);
    else j = json::from_msgpack(out);
    ASSERT_EQ(j["xs"].size(), xs.size());
    for (std::size_t i = 0; i < xs.size(); ++i) EXPECT_EQ(j["xs"][i].get<double>(), xs[i]) << i;
    EXPECT_EQ(j["s"], "a\"b\\c\n\x01");
    EXPECT_EQ(j["i"], -42);
    EXPECT_EQ(j["b"], false);
    EXPECT_EQ(j["nested"], json::parse("[{}, null]"));
  }
}

TEST(Codec, HostileInputsAreRejectedCleanly) {
  const std::string deep(100000, '[');
  EXPECT_THROW(Document::Parse(deep, Format::kJson), DecodeError);
  EXPECT_THROW(Document::Parse("{\"a\":1,\"a\":2}", Format::kJson), DecodeError);
  EXPECT_THROW(Document::Parse("[1,]", Format::kJson), DecodeError);
  EXPECT_THROW(Document::Parse("\"\\ud800\"", Format::kJson), DecodeError);
  EXPECT_THROW(Document::Parse("01", Format::kJson), DecodeError);
  EXPECT_THROW(Document::Parse("[Infinity]", Format::kJson), DecodeError);
  // CBOR array claiming 2^32 elements in 6 bytes: refused before allocating.
  const std::string huge("\x9a\xff\xff\xff\xff\x00", 6);
  EXPECT_THROW(Document::Parse(huge, Format::kCbor), DecodeError);
  const std::string huge_mp("\xdd\xff\xff\xff\xff\x00", 6);
  EXPECT_THROW(Document::Parse(huge_mp, Format::kMsgpack), DecodeError);
  std::string deep_cbor(10000, '\x81');
  deep_cbor += '\x01';
  EXPECT_THROW(Document::Parse(deep_cbor, Format::kCbor), DecodeError);
  // 10^5 distinct keys parse (duplicate check is not quadratic), duplicates among them do not.
  std::string many = "{";
  for (int i = 0; i < 100000; ++i) many += (i ? ",\"k" : "\"k") + std::to_string(i) + "\":0";
  EXPECT_NO_THROW(Document::Parse(many + "}", Format::kJson));
  EXPECT_THROW(Document::Parse(many + ",\"k7\":1}", Format::kJson), DecodeError);
}

// CBOR maps: definite ones decode in place into the arena, indefinite ones (0xbf ... 0xff)
// through a scratch list; both refuse duplicate and non-string keys and counts the input
// cannot hold.
TEST(Codec, CborMapsDefiniteAndIndefinite) {
  // {"a": 1, "b": [2.5]} definite (0xa2) and indefinite (0xbf ... 0xff)
  const std::string definite("\xa2\x61" "a" "\x01\x61" "b" "\x81\xfb\x40\x04\x00\x00\x00\x00\x00\x00", 16);
  const std::string indefinite("\xbf\x61" "a" "\x01\x61" "b" "\x81\xfb\x40\x04\x00\x00\x00\x00\x00\x00\xff", 17);
  for (const std::string& c : {definite, indefinite})
    EXPECT_EQ(ToJson(Document::Parse(c, Format::kCbor).root()), json::parse(R"({"a": 1.0, "b": [2.5]})"));
  EXPECT_THROW(Document::Parse(std::string("\xa2\x61" "a" "\x01\x61" "a" "\x02", 7), Format::kCbor), DecodeError);
  EXPECT_THROW(Document::Parse(std::string("\xbf\x61" "a" "\x01\x61" "a" "\x02\xff", 8), Format::kCbor),
               DecodeError);
  EXPECT_THROW(Document::Parse(std::string("\xa1\x01\x01", 3), Format::kCbor), DecodeError);
  // a map claiming 2^32 entries in 6 bytes, and one claiming 3 entries in 4 bytes
  EXPECT_THROW(Document::Parse(std::string("\xba\xff\xff\xff\xff\x00", 6), Format::kCbor), DecodeError);
  EXPECT_THROW(Document::Parse(std::string("\xa3\x61" "a" "\x01", 4), Format::kCbor), DecodeError);
  EXPECT_THROW(Document::Parse(std::string("\xbf\x61" "a" "\x01", 4), Format::kCbor), DecodeError);
}

TEST(Codec, MediaTypes) {
  Format f;
  EXPECT_TRUE(FormatFromMediaType("application/json; charset=utf-8", f));
  EXPECT_EQ(f, Format::kJson);
  EXPECT_TRUE(FormatFromMediaType("Application/CBOR", f));
  EXPECT_EQ(f, Format::kCbor);
  EXPECT_TRUE(FormatFromMediaType("application/x-msgpack", f));
  EXPECT_EQ(f, Format::kMsgpack);
  EXPECT_FALSE(FormatFromMediaType("text/html", f));
}

}  // namespace
}  // namespace chaindyn::api

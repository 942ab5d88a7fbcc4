// The wire formats: our decoders against nlohmann's encoders (an independent implementation),
// our writer against nlohmann's parser, and hostile inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "api/wire/value.hpp"
#include "api/wire/writer.hpp"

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

namespace chaindyn::api {
namespace {

// n doubles as the payload of an RFC 8746 typed array (tag 86: float64, little endian), made
// byte by byte (independent of the host's byte order and of the decoder under test).
std::vector<std::uint8_t> LittleEndianDoubles(const std::vector<double>& x) {
  std::vector<std::uint8_t> b;
  for (double d : x) {
    std::uint64_t bits;
    std::memcpy(&bits, &d, 8);
    for (int k = 0; k < 8; ++k) b.push_back(static_cast<std::uint8_t>(bits >> (8 * k)));
  }
  return b;
}

// nlohmann writes a binary value with subtype 86 as tag 86 + byte string: an independent encoder.
json TypedArray(const std::vector<double>& x) { return json::binary(LittleEndianDoubles(x), 86); }

std::string Cbor(const json& j) {
  const std::vector<std::uint8_t> v = json::to_cbor(j);
  return std::string(v.begin(), v.end());
}

TEST(Codec, CborTypedArraysDecodeToNumbers) {
  const std::vector<double> q = {0.1, -2.5e-300, 1e300, -0.0, 3.0, std::nextafter(1.0, 2.0)};
  const std::string body = Cbor({{"q", TypedArray(q)}, {"plain", {1.5, 2.5}}, {"empty", TypedArray({})}});
  const Document doc = Document::Parse(body, Format::kCbor);
  EXPECT_TRUE(doc.typed_arrays());
  const Value* v = doc.root().find("q");
  ASSERT_TRUE(v && v->is_array());
  ASSERT_EQ(v->size, q.size());
  for (std::size_t i = 0; i < q.size(); ++i) {
    ASSERT_TRUE((*v)[i].is_number());
    EXPECT_FALSE((*v)[i].integral);
    EXPECT_EQ(std::memcmp(&(*v)[i].number, &q[i], 8), 0) << i;  // bit for bit, -0.0 included
  }
  EXPECT_EQ(doc.root().find("empty")->size, 0u);
  EXPECT_FALSE(Document::Parse(Cbor({{"plain", {1.5, 2.5}}}), Format::kCbor).typed_arrays());
}

// Where decoding fails, the error names the value (a JSON pointer) besides the byte offset.
std::string PointerOf(const std::string& body, Format f) {
  try {
    Document::Parse(body, f);
  } catch (const DecodeError& e) {
    return e.pointer() + " | " + e.what();
  }
  return "decoded";
}

TEST(Codec, TypedArrayErrorsNameTheField) {
  const json states = {{{"q", TypedArray({1, 2})}}, {{"q", TypedArray({1, 2})}, {"qd", TypedArray({1, 2, 3})}}};
  std::string body = Cbor({{"states", states}});
  // Truncated: the last typed array's byte string runs past the end of the body.
  std::string cut = body.substr(0, body.size() - 5);
  EXPECT_EQ(PointerOf(cut, Format::kCbor).substr(0, 20), "/states/1/qd | malfo");
  EXPECT_NE(PointerOf(cut, Format::kCbor).find("typed array of 24 bytes, but only 19 remain"), std::string::npos);
  // A byte count that is not a multiple of 8.
  json odd = {{"q", json::binary(std::vector<std::uint8_t>(12, 0), 86)}};
  EXPECT_NE(PointerOf(Cbor(odd), Format::kCbor).find("typed array (tag 86) of 12 bytes"), std::string::npos)
      << PointerOf(Cbor(odd), Format::kCbor);
  EXPECT_EQ(PointerOf(Cbor(odd), Format::kCbor).substr(0, 5), "/q | ");
  // Other typed arrays (tag 85: float32 little endian) are refused, not misread.
  json f32 = {{"q", json::binary(std::vector<std::uint8_t>(8, 0), 85)}};
  EXPECT_NE(PointerOf(Cbor(f32), Format::kCbor).find("typed array tag 85 is not accepted"), std::string::npos)
      << PointerOf(Cbor(f32), Format::kCbor);
  EXPECT_EQ(PointerOf(Cbor(f32), Format::kCbor).substr(0, 5), "/q | ");
  // Tag 86 around something other than a byte string; a byte string without the tag.
  EXPECT_NE(PointerOf(std::string("\xa1\x61q\xd8\x56\x82\x01\x02", 9), Format::kCbor).find("/q | "), std::string::npos);
  EXPECT_NE(PointerOf(Cbor({{"a", {json::binary({1, 2, 3})}}}), Format::kCbor).find("/a/0 | "), std::string::npos);
  // JSON errors name the value too; the escapes of RFC 6901 in keys.
  EXPECT_EQ(PointerOf(R"({"states":[{"q":[1,2]},{"q":[1,x]}]})", Format::kJson).substr(0, 14), "/states/1/q/1 ");
  EXPECT_EQ(PointerOf(R"({"a/b~c":[tru]})", Format::kJson).substr(0, 12), "/a~1b~0c/0 |");
  EXPECT_EQ(PointerOf("[1,2", Format::kJson).substr(0, 2), " |");
}

TEST(Codec, WriterWritesTypedArraysWhenAsked) {
  const std::vector<double> x = {0.25, -1e-310, 7.0, -3.5};
  for (bool typed : {false, true}) {
    Writer w(Format::kCbor);
    w.set_typed_arrays(typed);
    w.BeginObject();
    w.Key("tau");
    w.Numbers(x.data(), x.size());
    w.Key("every_other");
    w.Numbers(x.data(), 2, 2);
    w.MemberInt("n", 4);
    w.End();
    const std::string& out = w.buffer();
    const json j = json::from_cbor(out, true, true, json::cbor_tag_handler_t::store);
    if (!typed) {
      EXPECT_EQ(j["tau"], json(x));
      continue;
    }
    ASSERT_TRUE(j["tau"].is_binary());
    EXPECT_EQ(j["tau"].get_binary().subtype(), 86u);
    EXPECT_EQ(std::vector<std::uint8_t>(j["tau"].get_binary()), LittleEndianDoubles(x));
    EXPECT_EQ(std::vector<std::uint8_t>(j["every_other"].get_binary()), LittleEndianDoubles({0.25, 7.0}));
    EXPECT_EQ(j["n"], 4);
    // and our own decoder reads it back to the same doubles
    const Document doc = Document::Parse(out, Format::kCbor);
    for (std::size_t i = 0; i < x.size(); ++i) EXPECT_EQ(doc.root().find("tau")->items()[i].number, x[i]);
  }
  Writer json_writer(Format::kJson);
  json_writer.set_typed_arrays(true);  // JSON has no typed arrays: ignored
  json_writer.Numbers(x.data(), 2);
  EXPECT_EQ(json_writer.buffer(), "[0.25,-1e-310]");
}

}  // namespace
}  // namespace chaindyn::api

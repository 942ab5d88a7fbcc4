// api/http/trusted_proxies.hpp: CIDR matching and the rightmost untrusted X-Forwarded-For entry.
#include "api/http/trusted_proxies.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace chaindyn::api {
namespace {

TEST(TrustedProxies, AddressesAndBlocksMatchBitForBit) {
  const TrustedProxies t = TrustedProxies::Parse("127.0.0.1, 10.0.0.0/8,172.16.0.0/12 ,fd00::/8,::1");
  EXPECT_TRUE(t.Contains("127.0.0.1"));
  EXPECT_FALSE(t.Contains("127.0.0.2"));
  EXPECT_TRUE(t.Contains("10.255.1.2"));
  EXPECT_FALSE(t.Contains("11.0.0.1"));
  EXPECT_TRUE(t.Contains("172.31.255.255"));  // /12: 172.16 .. 172.31
  EXPECT_FALSE(t.Contains("172.32.0.1"));
  EXPECT_TRUE(t.Contains("fd12:3456::1"));
  EXPECT_FALSE(t.Contains("fe80::1"));
  EXPECT_TRUE(t.Contains("::1"));
  EXPECT_FALSE(t.Contains("not-an-address"));
  EXPECT_TRUE(TrustedProxies::Parse("0.0.0.0/0").Contains("203.0.113.9"));
  EXPECT_TRUE(TrustedProxies::Parse("").empty());
}

TEST(TrustedProxies, BadEntriesAreNamed) {
  for (const char* bad : {"10.0.0.0/33", "nginx", "10.0.0.1,,", "::1/129", "10.0.0.0/", "10.0.0.0/x"}) {
    try {
      TrustedProxies::Parse(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("trusted-proxies"), std::string::npos) << e.what();
    }
  }
}

TEST(TrustedProxies, TheClientIsTheRightmostEntryThatIsNotATrustedProxy) {
  const TrustedProxies t = TrustedProxies::Parse("127.0.0.1,10.0.0.0/8");
  // nginx (10.0.0.5) received from 203.0.113.7; what the client wrote itself (1.2.3.4) is ignored
  EXPECT_EQ(t.ClientOf("10.0.0.5", "1.2.3.4, 203.0.113.7"), "203.0.113.7");
  // two trusted hops
  EXPECT_EQ(t.ClientOf("127.0.0.1", "198.51.100.2, 10.1.1.1"), "198.51.100.2");
  // an untrusted peer's X-Forwarded-For is not read
  EXPECT_EQ(t.ClientOf("192.0.2.1", "198.51.100.2"), "192.0.2.1");
  // no header: the peer
  EXPECT_EQ(t.ClientOf("127.0.0.1", ""), "127.0.0.1");
  // garbage stops the walk at the last address seen
  EXPECT_EQ(t.ClientOf("127.0.0.1", "198.51.100.2, bogus, 10.2.2.2"), "10.2.2.2");
  // every hop trusted: the leftmost
  EXPECT_EQ(t.ClientOf("127.0.0.1", "10.3.3.3, 10.4.4.4"), "10.3.3.3");
  EXPECT_EQ(TrustedProxies().ClientOf("127.0.0.1", "198.51.100.2"), "127.0.0.1");
}

}  // namespace
}  // namespace chaindyn::api

// The settings table (api/limits.cpp): flags, environment names, bounds, and the README's
// settings section, which must be the output of `chaindyn-server --help-markdown`.
#include "api/limits.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>

namespace chaindyn::api::test {

namespace {
std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST(Settings, ReadmeTableIsTheHelpMarkdownOutput) {
  const std::string readme = ReadFile(std::string(CHAINDYN_SOURCE_DIR) + "/README.md");
  const std::string begin = "<!-- settings: chaindyn-server --help-markdown -->\n", end = "<!-- /settings -->";
  const auto b = readme.find(begin), e = readme.find(end);
  ASSERT_NE(b, std::string::npos) << "README.md lacks the settings marker";
  ASSERT_NE(e, std::string::npos);
  EXPECT_EQ(readme.substr(b + begin.size(), e - b - begin.size()), SettingsMarkdown(ServerDefaults()))
      << "regenerate the README table with: chaindyn-server --help-markdown";
}

TEST(Settings, EveryRowHasAUniqueFlagHelpAndParser) {
  std::set<std::string> flags;
  for (const Setting& s : SettingsTable()) {
    EXPECT_TRUE(flags.insert(s.flag).second) << s.flag;
    EXPECT_NE(std::string(s.help), "") << s.flag;
    EXPECT_NE(s.show, nullptr) << s.flag;
    EXPECT_NE(s.set, nullptr) << s.flag;
  }
  EXPECT_EQ(EnvName("max-body-bytes"), "CHAINDYN_MAX_BODY_BYTES");
}

TEST(Settings, SettingAValueShowsIt) {
  Options o;
  SetOption(o, "max-frames", "123");
  EXPECT_EQ(o.limits.max_frames, 123u);
  SetOption(o, "compute-timeout", "2.5");
  EXPECT_EQ(o.limits.compute_timeout_s, 2.5);
  SetOption(o, "host", "0.0.0.0");
  EXPECT_EQ(o.host, "0.0.0.0");
  SetOption(o, "package-path", "/a::/b");
  ASSERT_EQ(o.package_paths.size(), 2u);
  EXPECT_EQ(o.package_paths[1], "/b");
  for (const Setting& s : SettingsTable()) {
    if (std::string(s.flag) == "max-frames") {
      EXPECT_EQ(s.show(o), "123");
    }
  }
}

TEST(Settings, DefaultsRoundTripThroughTheirText) {
  const Options d;
  for (const Setting& s : SettingsTable()) {
    const std::string text = s.show(d);
    if (text.empty() || std::string(s.flag) == "renderers") continue;  // unset: nothing to parse
    Options o;
    SetOption(o, s.flag, text);
    EXPECT_EQ(s.show(o), text) << s.flag;
  }
}

TEST(Settings, BoundsAndUnknownFlagsAreRefusedWithTheFlagNamed) {
  Options o;
  try {
    SetOption(o, "max-json-depth", "1");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "--max-json-depth: must be >= 2");
  }
  try {
    SetOption(o, "threads", "many");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "--threads: 'many' is not a number");
  }
  EXPECT_THROW(SetOption(o, "no-such-flag", "1"), std::invalid_argument);
  EXPECT_NO_THROW(SetOption(o, "result-ttl", "0"));
  EXPECT_THROW(SetOption(o, "result-ttl", "-1"), std::invalid_argument);
}

// --max-image-side defaults to the renderer's largest picture side and may lower it, not
// raise it: a larger value would pass the API's checks and then be refused by the renderer.
TEST(Settings, ImageSideIsTheRenderersLargestAtMost) {
  Options o;
  EXPECT_EQ(o.limits.max_image_side, render::kMaxImageSide);
  EXPECT_EQ(o.limits.max_image_side, render::RenderLimits{}.max_width);
  EXPECT_EQ(o.limits.max_image_side, render::RenderLimits{}.max_height);
  SetOption(o, "max-image-side", "1000");
  EXPECT_EQ(o.limits.max_image_side, 1000);
  SetOption(o, "max-image-side", std::to_string(render::kMaxImageSide));
  EXPECT_EQ(o.limits.max_image_side, render::kMaxImageSide);
  try {
    SetOption(o, "max-image-side", std::to_string(render::kMaxImageSide + 1));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "--max-image-side: must be <= " + std::to_string(render::kMaxImageSide));
  }
  EXPECT_EQ(o.limits.max_image_side, render::kMaxImageSide);  // unchanged by the refused value
  EXPECT_THROW(SetOption(o, "max-image-side", "0"), std::invalid_argument);
}

TEST(Settings, HelpListsEveryFlagWithEnvAndDefault) {
  const std::string help = HelpText(ServerDefaults());
  for (const Setting& s : SettingsTable()) {
    EXPECT_NE(help.find(std::string("--") + s.flag), std::string::npos) << s.flag;
    EXPECT_NE(help.find("env " + EnvName(s.flag)), std::string::npos) << s.flag;
  }
  EXPECT_NE(help.find("default 2000\n"), std::string::npos);  // --max-frames, from Limits{}
}

}  // namespace chaindyn::api::test

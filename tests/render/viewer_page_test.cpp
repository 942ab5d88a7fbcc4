#include "render/viewer_page.hpp"

#include <gtest/gtest.h>

#include <regex>

#include "core/types.hpp"

namespace chaindyn::render {
namespace {

ViewerPageOptions Three() {
  ViewerPageOptions o;
  o.title = "Panda swing";
  o.frame_urls = {"frames/0.png", "frames/1.png", "frames/2.png"};
  o.fps = 25;
  o.plot_url = "plot.svg";
  return o;
}

TEST(ViewerPage, ListsTheFramesThePlotAndTheRate) {
  const std::string page = ViewerPage(Three());
  EXPECT_EQ(page.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(page.find(R"(["frames/0.png","frames/1.png","frames/2.png"])"), std::string::npos);
  EXPECT_NE(page.find("var fps = 25"), std::string::npos);
  EXPECT_NE(page.find(R"(src="plot.svg")"), std::string::npos);
  EXPECT_NE(page.find("<title>Panda swing</title>"), std::string::npos);
  EXPECT_NE(page.find("id=\"slider\""), std::string::npos);
  EXPECT_NE(page.find("id=\"play\""), std::string::npos);
}

TEST(ViewerPage, FetchesNothingFromOutside) {
  const std::string page = ViewerPage(Three());
  EXPECT_EQ(page.find("http://"), std::string::npos);
  EXPECT_EQ(page.find("https://"), std::string::npos);
  EXPECT_EQ(page.find("//cdn"), std::string::npos);
  EXPECT_EQ(page.find("<link"), std::string::npos);
  EXPECT_FALSE(std::regex_search(page, std::regex("<script[^>]+src")));
  EXPECT_NE(page.find("default-src 'none'"), std::string::npos);  // and the CSP forbids it anyway
}

TEST(ViewerPage, EscapesHostileStrings) {
  ViewerPageOptions o = Three();
  o.title = "<script>alert(1)</script>";
  o.frame_urls = {"a\"</script><script>alert(2)</script>.png"};
  o.plot_url = "x\" onerror=\"alert(3)";
  const std::string page = ViewerPage(o);
  EXPECT_EQ(page.find("<script>alert"), std::string::npos);
  EXPECT_EQ(page.find("onerror=\"alert"), std::string::npos);
  EXPECT_NE(page.find("&lt;script&gt;alert(1)"), std::string::npos);
  EXPECT_EQ(JsString("a\"b\\</"), "\"a\\u0022b\\u005c\\u003c/\"");
  EXPECT_EQ(HtmlEscape("<a href='x'>&"), "&lt;a href=&#39;x&#39;&gt;&amp;");
}

TEST(ViewerPage, RejectsNoFramesAndBadFps) {
  ViewerPageOptions o = Three();
  o.frame_urls.clear();
  EXPECT_THROW(ViewerPage(o), InvalidArgument);
  o = Three();
  o.fps = 0;
  EXPECT_THROW(ViewerPage(o), InvalidArgument);
  o.plot_url.clear();
  o.fps = 30;
  EXPECT_EQ(ViewerPage(o).find("id=\"plot\""), std::string::npos);
}

}  // namespace
}  // namespace chaindyn::render

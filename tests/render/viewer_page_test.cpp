#include "render/viewer_page.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

#include "core/types.hpp"
#include "render/frames.hpp"
#include "render/png.hpp"
#include "render_test_robots.hpp"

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

TEST(ViewerPage, ResolveFollowsRfc3986) {
  EXPECT_EQ(Resolve("/simulations/abc/view", "frames/0.png"), "/simulations/abc/frames/0.png");
  EXPECT_EQ(Resolve("/a/b/c", "../d"), "/a/d");
  EXPECT_EQ(Resolve("/a/b/c", "./d"), "/a/b/d");
  EXPECT_EQ(Resolve("/a/b/c", "/x"), "/x");
}

TEST(ViewerPage, SimulationUrlsResolveAtTheViewRoute) {
  const std::string id = "3f2a9c0d1e";
  ViewerPageOptions o;
  o.frame_urls = SimulationFrameUrls(3);
  o.plot_url = kSimulationPlotUrl;
  const std::vector<std::string> urls = PageUrls(ViewerPage(o));
  ASSERT_EQ(urls.size(), 4u);  // the plot's src and three frames
  const std::string route = "/simulations/" + id + "/view";
  EXPECT_EQ(Resolve(route, urls[0]), "/simulations/" + id + "/plot.svg");
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(Resolve(route, urls[1 + k]), "/simulations/" + id + "/frames/" + std::to_string(k) + ".png");
  // behind a proxy prefix too
  EXPECT_EQ(Resolve("/chaindyn" + route, urls[1]), "/chaindyn/simulations/" + id + "/frames/0.png");
  // the id-prefixed form resolves one level too deep at this route
  EXPECT_EQ(Resolve(route, id + "/frames/0.png"), "/simulations/" + id + "/" + id + "/frames/0.png");
}

}  // namespace
}  // namespace chaindyn::render

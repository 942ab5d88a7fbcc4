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

}  // namespace
}  // namespace chaindyn::render

namespace chaindyn::render {
namespace {

// RFC 3986 section 5.2 reference resolution of a relative-path reference against an absolute
// path, as a browser resolves an <img src> against the page's URL path.
std::string RemoveDotSegments(const std::string& path) {
  std::vector<std::string> out;
  std::string seg;
  std::istringstream in(path.substr(1));
  std::vector<std::string> segs;
  while (std::getline(in, seg, '/')) segs.push_back(seg);
  if (!path.empty() && path.back() == '/') segs.push_back("");
  for (std::size_t i = 0; i < segs.size(); ++i) {
    if (segs[i] == ".") {
      if (i + 1 == segs.size()) out.push_back("");
    } else if (segs[i] == "..") {
      if (!out.empty()) out.pop_back();
      if (i + 1 == segs.size()) out.push_back("");
    } else {
      out.push_back(segs[i]);
    }
  }
  std::string r;
  for (const auto& s : out) r += "/" + s;
  return r.empty() ? "/" : r;
}
std::string Resolve(const std::string& base_path, const std::string& ref) {
  if (ref.rfind("/", 0) == 0) return RemoveDotSegments(ref);
  const std::string merged = base_path.substr(0, base_path.rfind('/') + 1) + ref;  // 5.2.3 merge
  return RemoveDotSegments(merged);
}

// Every URL the page loads: the frames' JS array and every src attribute.
std::vector<std::string> PageUrls(const std::string& page) {
  std::vector<std::string> urls;
  const std::regex src(R"re(src="([^"]*)")re");
  for (std::sregex_iterator it(page.begin(), page.end(), src), end; it != end; ++it) urls.push_back((*it)[1]);
  const auto a = page.find("var urls = [");
  const auto b = page.find("]", a);
  const std::string array = page.substr(a + 12, b - a - 12);
  const std::regex str(R"re("([^"]*)")re");
  for (std::sregex_iterator it(array.begin(), array.end(), str), end; it != end; ++it) urls.push_back((*it)[1]);
  return urls;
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

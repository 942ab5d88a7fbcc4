// chaindyn/render/limits.hpp — the largest picture a Renderer draws. Header only and without
// dependencies, so that the API's settings can take their defaults from it (api/limits.hpp:
// --max-image-side) without including the renderer.
#pragma once

namespace chaindyn::render {

// The largest width and height of a picture (pixels): a 4096 x 4096 frame is 64 MiB of RGBA
// (pictures over 2048 x 2048 are drawn without supersampling). The server's --max-image-side
// defaults to it and may only lower it.
inline constexpr int kMaxImageSide = 4096;

struct RenderLimits {
  int max_width = kMaxImageSide;   // pixels
  int max_height = kMaxImageSide;  // pixels
};

}  // namespace chaindyn::render

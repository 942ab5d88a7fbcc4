// chaindyn/render/caption.hpp — a line of text drawn into a frame's pixels (the time of a
// simulation frame, "t = 1.20 s"), with a tiny built-in 5 x 7 bitmap font: no font files.
//
// Glyphs: the digits, space, . , - + = : / ( ) and the lower-case letters; any other byte is
// drawn as a box. Each glyph cell is 6 x 7 font pixels (1 column of spacing), each font pixel
// `scale` x `scale` image pixels. The text sits on a light plate (the background's
// colour, 80% opaque) so it reads over the robot or the grid.
#pragma once

#include <cstdint>
#include <string>

namespace chaindyn::render {

// The caption of frame time t (seconds): "t = 1.20 s" (two decimals).
std::string TimeCaption(double t);

// Size in image pixels of `text` at `scale` (without the plate's margin).
int CaptionWidth(const std::string& text, int scale);
int CaptionHeight(int scale);

// Draws `text` with its top-left corner at (x, y) (image pixels, y down) into RGBA pixels of
// width w and height h whose rows are stored bottom-up if `bottom_up` (an OpenGL buffer) or
// top-down. Clipped to the image. rgb: the text colour; plate: the plate's colour.
void DrawCaption(std::uint8_t* rgba, int w, int h, bool bottom_up, int x, int y, int scale, const std::string& text,
                 const std::uint8_t rgb[3], const std::uint8_t plate[3]);

}  // namespace chaindyn::render

// nefem — writing RGB images as PNG (zlib), atomically.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace nefem::io {

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  ///< row-major, 3 bytes per pixel, top row first
  Image(int w, int h, std::uint8_t r = 255, std::uint8_t g = 255, std::uint8_t b = 255);
  void set(int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b);
};

/// Writes `img` as an 8-bit RGB PNG (temp file, then rename). Throws Error(BadUsage) naming the
/// path when it cannot be written.
void write_png(const Image& img, const std::string& path);

}  // namespace nefem::io

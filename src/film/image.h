// RGB float images and their files: OpenEXR, PFM and PNG (8-bit sRGB).
// Pixels hold linear RGB radiance (Rec. 709 primaries), row-major, row 0 at the top of the picture.
#pragma once

#include "core/math.h"

#include <cstddef>
#include <filesystem>
#include <vector>

namespace candela {

struct Image {
  int width = 0, height = 0;
  std::vector<Vec3f> pixels;  // width * height, row-major, row 0 = top, column 0 = left

  Image() = default;
  Image(int w, int h, Vec3f fill = {}) : width(w), height(h), pixels(std::size_t(w) * std::size_t(h), fill) {}

  // Pixel (x, y) with x in [0, width) to the right and y in [0, height) downwards. Not bounds-checked.
  Vec3f& at(int x, int y) { return pixels[std::size_t(y) * std::size_t(width) + std::size_t(x)]; }
  const Vec3f& at(int x, int y) const { return pixels[std::size_t(y) * std::size_t(width) + std::size_t(x)]; }
};

struct ImageWriteOptions {
  // PNG only: linear values are scaled by 2^exposure before the sRGB encoding. EXR and PFM store the
  // radiance unchanged.
  float exposure = 0;
};

// Writes img to path; the format comes from the extension (case-insensitive):
//   .exr  float32 R, G, B channels, ZIP compression;
//   .pfm  colour "PF", little-endian (scale -1.0), rows stored bottom to top as the format requires;
//   .png  8-bit sRGB: value * 2^exposure, sRGB OETF, clamp to [0, 1], round to the nearest of 256 levels.
// Pixels with a NaN or infinite component are written as black (0, 0, 0): no file ever holds a NaN or Inf.
// Returns the number of pixels so replaced (0 for a clean image).
// The write is atomic: the file is encoded in memory, written to a temporary ".<name>.tmp-<pid>-<n>" in
// the target directory, fsync'ed and renamed over path; a reader sees the old file or the complete new one.
// Throws UserError "<path>: unknown image format '.xyz' (use .exr, .pfm or .png)" for another extension,
// and "<path>: cannot write: <reason>" for an empty image or any I/O failure, after removing the temporary.
std::size_t write_image(const std::filesystem::path& path, const Image& img,
                        const ImageWriteOptions& opt = {});

// Reads an image; the format comes from the extension (case-insensitive):
//   .exr          any scanline or tiled RGB/RGBA EXR of half, float or uint channels (alpha is dropped);
//                 a greyscale file with only a Y channel is replicated to RGB; channels missing from
//                 R, G, B read as 0. The image is the data window, its top-left pixel at (0, 0).
//   .pfm          "PF" (colour) or "Pf" (greyscale), either byte order (the sign of the scale); values
//                 are multiplied by |scale| when it is not 1; rows are flipped to top-down.
//   .hdr          Radiance RGBE via stb_image's float loader, linear as stored (environment maps).
//   .png / .jpg / .jpeg   8- or 16-bit via stb_image, decoded from sRGB to linear.
// Throws UserError "<path>: unknown image format '.xyz' (use .exr, .pfm, .hdr, .png or .jpg)", or
// "<path>: cannot read image: <reason>" for a missing or unreadable file and for any truncated,
// malformed or oversized content. Never crashes on garbage input.
Image read_image(const std::filesystem::path& path);

// 8-bit sRGB of linear pixels, 3 bytes a pixel, as the PNG writer encodes them: value * 2^exposure,
// the sRGB OETF, clamped to [0, 1] (NaN to 0), rounded to the nearest of 256 levels. For video frames
// and the viewer's texture.
std::vector<unsigned char> encode_srgb8(const std::vector<Vec3f>& pixels, float exposure);

// The sRGB transfer functions (IEC 61966-2-1), on [0, 1]: encoded = linear_to_srgb(linear).
float linear_to_srgb(float linear);
float srgb_to_linear(float encoded);

}  // namespace candela

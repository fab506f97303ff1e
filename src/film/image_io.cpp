// Image files: every format is encoded to / decoded from a byte buffer in memory, so that all file I/O
// goes through two small POSIX routines (an atomic write and a whole-file read) with uniform errors.
#include "film/image.h"

#include "core/error.h"
#include "core/files.h"

#include <OpenEXR/Iex.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <stb_image.h>
#include <stb_image_write.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

namespace candela {

float linear_to_srgb(float linear) {
  return linear <= 0.0031308f ? 12.92f * linear : 1.055f * std::pow(linear, 1.0f / 2.4f) - 0.055f;
}

std::vector<unsigned char> encode_srgb8(const std::vector<Vec3f>& px, float exposure) {
  const float scale = std::exp2(exposure);
  std::vector<unsigned char> rgb(px.size() * 3);
  for (std::size_t i = 0; i < rgb.size(); ++i) {
    float s = linear_to_srgb(px[i / 3][int(i % 3)] * scale);
    s = s > 0 ? std::min(s, 1.0f) : 0.0f;  // also maps NaN (from a NaN exposure) to 0
    rgb[i] = static_cast<unsigned char>(std::lround(s * 255.0f));
  }
  return rgb;
}

float srgb_to_linear(float encoded) {
  return encoded <= 0.04045f ? encoded / 12.92f : std::pow((encoded + 0.055f) / 1.055f, 2.4f);
}

namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<char>;

// Limits that keep a garbage header from requesting gigabytes.
constexpr int kMaxDimension = 1 << 16;
constexpr std::int64_t kMaxPixels = std::int64_t(1) << 26;  // 8192 x 8192: 768 MB of float RGB

// Failures inside this file throw std::runtime_error (or OpenEXR's exceptions, which derive from
// std::exception); the two public functions turn them into one UserError line naming the file.
[[noreturn]] void fail(const std::string& reason) { throw std::runtime_error(reason); }
[[noreturn]] void fail_errno(int err) { fail(std::generic_category().message(err)); }

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

std::string lower_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

void check_size(std::int64_t w, std::int64_t h) {
  if (w <= 0 || h <= 0 || w > kMaxDimension || h > kMaxDimension || w * h > kMaxPixels)
    fail(fmt::format("unsupported image size {}x{}", w, h));
}

// ---------------------------------------------------------------------------------------------------
// File I/O

// Closes the descriptor on scope exit unless released.
struct FileDescriptor {
  int fd = -1;
  ~FileDescriptor() {
    if (fd >= 0) ::close(fd);
  }
  int release() { return std::exchange(fd, -1); }
};

// The whole content of a regular file.
Bytes read_file(const fs::path& path) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer (it is refused below as not a regular file)
  FileDescriptor file{::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK)};
  if (file.fd < 0) fail_errno(errno);
  struct stat st {};
  if (::fstat(file.fd, &st) != 0) fail_errno(errno);
  if (!S_ISREG(st.st_mode)) fail("not a regular file");
  Bytes data(std::size_t(st.st_size));
  std::size_t done = 0;
  while (done < data.size()) {
    ssize_t n = ::read(file.fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail_errno(errno);
    if (n == 0) break;  // the file shrank while reading
    done += std::size_t(n);
  }
  data.resize(done);
  return data;
}

// ---------------------------------------------------------------------------------------------------
// OpenEXR

class MemoryOStream final : public Imf::OStream {
 public:
  MemoryOStream(Bytes& out, const char* name) : Imf::OStream(name), out_(out) {}
  void write(const char c[], int n) override {
    std::size_t end = pos_ + std::size_t(n);
    if (end > out_.size()) out_.resize(end);
    std::memcpy(out_.data() + pos_, c, std::size_t(n));
    pos_ = end;
  }
  uint64_t tellp() override { return pos_; }
  void seekp(uint64_t pos) override { pos_ = pos; }

 private:
  Bytes& out_;
  std::size_t pos_ = 0;
};

class MemoryIStream final : public Imf::IStream {
 public:
  MemoryIStream(const Bytes& data, const char* name) : Imf::IStream(name), data_(data) {}
  // Contract of Imf::IStream: throw if fewer than n bytes remain; return false after the last byte.
  bool read(char c[], int n) override {
    if (n < 0 || pos_ > data_.size() || std::size_t(n) > data_.size() - pos_)
      throw Iex::InputExc("unexpected end of file");
    std::memcpy(c, data_.data() + pos_, std::size_t(n));
    pos_ += std::size_t(n);
    return pos_ < data_.size();
  }
  uint64_t tellg() override { return pos_; }
  void seekg(uint64_t pos) override { pos_ = pos; }  // read() checks the bounds

 private:
  const Bytes& data_;
  std::size_t pos_ = 0;
};

// Slices of the R, G, B floats of a Vec3f buffer whose first pixel is data-window pixel dw.min.
Imf::FrameBuffer rgb_frame_buffer(std::vector<Vec3f>& px, const Imath::Box2i& dw, bool grey = false) {
  static_assert(sizeof(Vec3f) == 3 * sizeof(float));
  const std::size_t xs = sizeof(Vec3f), ys = xs * std::size_t(dw.max.x - dw.min.x + 1);
  Imf::FrameBuffer fb;
  if (grey) {
    fb.insert("Y", Imf::Slice::Make(Imf::FLOAT, &px[0].x, dw, xs, ys));
    return fb;
  }
  fb.insert("R", Imf::Slice::Make(Imf::FLOAT, &px[0].x, dw, xs, ys));
  fb.insert("G", Imf::Slice::Make(Imf::FLOAT, &px[0].y, dw, xs, ys));
  fb.insert("B", Imf::Slice::Make(Imf::FLOAT, &px[0].z, dw, xs, ys));
  return fb;
}

Bytes encode_exr(const Image& img, std::vector<Vec3f>& px, const std::string& name) {
  Imf::Header header(img.width, img.height);
  header.compression() = Imf::ZIP_COMPRESSION;
  for (const char* c : {"R", "G", "B"}) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
  Bytes out;
  MemoryOStream os(out, name.c_str());
  {
    Imf::OutputFile file(os, header);  // its destructor writes the line offset table
    file.setFrameBuffer(rgb_frame_buffer(px, header.dataWindow()));
    file.writePixels(img.height);
  }
  return out;
}

Image decode_exr(const Bytes& data, const std::string& name) {
  // OpenEXR's own header sanity check then rejects absurd sizes before allocating anything
  static const bool limits_set = [] {
    Imf::Header::setMaxImageSize(kMaxDimension, kMaxDimension);
    Imf::Header::setMaxTileSize(kMaxDimension, kMaxDimension);
    return true;
  }();
  (void)limits_set;

  MemoryIStream is(data, name.c_str());
  Imf::InputFile file(is);
  const Imath::Box2i dw = file.header().dataWindow();
  check_size(std::int64_t(dw.max.x) - dw.min.x + 1, std::int64_t(dw.max.y) - dw.min.y + 1);
  const Imf::ChannelList& channels = file.header().channels();
  bool rgb = channels.findChannel("R") || channels.findChannel("G") || channels.findChannel("B");
  if (!rgb && !channels.findChannel("Y")) fail("no R, G, B or Y channel");

  Image img(dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1);
  file.setFrameBuffer(rgb_frame_buffer(img.pixels, dw, !rgb));
  file.readPixels(dw.min.y, dw.max.y);
  if (!rgb)
    for (Vec3f& p : img.pixels) p = Vec3f(p.x);
  return img;
}

// ---------------------------------------------------------------------------------------------------
// PFM (Portable Float Map): "PF" or "Pf", width, height, scale (negative = little-endian), each header
// field separated by whitespace and the last followed by exactly one whitespace character, then
// float32 rows from the bottom of the picture to the top.

void append_f32_le(Bytes& out, float v) {
  auto bits = std::bit_cast<std::uint32_t>(v);
  for (int i = 0; i < 4; ++i) out.push_back(char((bits >> (8 * i)) & 0xffu));
}

Bytes encode_pfm(const Image& img, const std::vector<Vec3f>& px) {
  std::string header = fmt::format("PF\n{} {}\n-1.0\n", img.width, img.height);
  Bytes out(header.begin(), header.end());
  out.reserve(out.size() + px.size() * 12);
  for (int y = img.height - 1; y >= 0; --y) {
    const Vec3f* row = px.data() + std::size_t(y) * std::size_t(img.width);
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 3; ++c) append_f32_le(out, row[x][c]);
  }
  return out;
}

Image decode_pfm(const Bytes& data) {
  // Header
  std::size_t pos = 0;
  auto is_space = [&](std::size_t i) { return std::isspace(static_cast<unsigned char>(data[i])) != 0; };
  auto token = [&]() {
    while (pos < data.size() && is_space(pos)) ++pos;
    std::size_t start = pos;
    while (pos < data.size() && !is_space(pos)) ++pos;
    return std::string_view(data.data() + start, pos - start);
  };
  auto number = [&](auto& value, const char* what) {
    std::string_view t = token();
    auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
    if (ec != std::errc() || end != t.data() + t.size() || t.empty())
      fail(fmt::format("invalid PFM header: bad {} '{}'", what, t.substr(0, 20)));
  };
  std::string_view magic = token();
  if (magic != "PF" && magic != "Pf") fail("not a PFM file (it does not start with \"PF\" or \"Pf\")");
  const int channels = magic == "PF" ? 3 : 1;
  int w = 0, h = 0;
  float scale = 0;
  number(w, "width");
  number(h, "height");
  number(scale, "scale");
  if (!std::isfinite(scale) || scale == 0) fail("invalid PFM header: scale must be finite and non-zero");
  check_size(w, h);
  if (pos >= data.size()) fail("truncated PFM: no pixel data");
  ++pos;  // the single whitespace character that ends the header

  // Pixel data
  const std::size_t count = std::size_t(w) * std::size_t(h) * std::size_t(channels);
  if (data.size() - pos < count * 4)
    fail(fmt::format("truncated PFM: expected {} bytes of pixel data, found {}", count * 4,
                     data.size() - pos));
  const bool little = scale < 0;
  const float factor = std::abs(scale) == 1 ? 1.0f : std::abs(scale);
  auto value = [&](std::size_t i) {
    const auto* b = reinterpret_cast<const unsigned char*>(data.data() + pos + 4 * i);
    std::uint32_t bits = 0;
    for (int k = 0; k < 4; ++k) bits |= std::uint32_t(b[little ? k : 3 - k]) << (8 * k);
    return std::bit_cast<float>(bits) * factor;
  };
  Image img(w, h);
  std::size_t i = 0;
  for (int y = h - 1; y >= 0; --y)
    for (int x = 0; x < w; ++x, i += std::size_t(channels))
      img.at(x, y) = channels == 3 ? Vec3f(value(i), value(i + 1), value(i + 2)) : Vec3f(value(i));
  return img;
}

// ---------------------------------------------------------------------------------------------------
// PNG (write) and PNG / JPEG (read) via stb

Bytes encode_png(const Image& img, const std::vector<Vec3f>& px, float exposure) {
  const std::vector<unsigned char> rgb = encode_srgb8(px, exposure);
  Bytes out;
  auto append = [](void* context, void* bytes, int size) {
    auto* o = static_cast<Bytes*>(context);
    const auto* b = static_cast<const char*>(bytes);
    o->insert(o->end(), b, b + size);
  };
  if (!stbi_write_png_to_func(append, &out, img.width, img.height, 3, rgb.data(), img.width * 3))
    fail("PNG encoding failed");
  return out;
}

Image decode_stb(const Bytes& data) {
  if (data.size() > std::size_t(std::numeric_limits<int>::max())) fail("file too large");
  stbi_set_flip_vertically_on_load_thread(0);  // whatever another module chose globally: row 0 = top
  int w = 0, h = 0, n = 0;
  // The size first, so that a header claiming a huge image is refused before stb allocates it.
  if (stbi_info_from_memory(reinterpret_cast<const stbi_uc*>(data.data()), int(data.size()), &w, &h, &n))
    check_size(w, h);
  std::unique_ptr<stbi_uc, decltype(&stbi_image_free)> px(
      stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(data.data()), int(data.size()), &w, &h, &n, 3),
      &stbi_image_free);
  if (!px) {
    const char* reason = stbi_failure_reason();
    fail(fmt::format("stb_image: {}", reason ? reason : "decoding failed"));
  }
  check_size(w, h);

  std::array<float, 256> to_linear;
  for (int i = 0; i < 256; ++i) to_linear[std::size_t(i)] = srgb_to_linear(float(i) / 255.0f);
  Image img(w, h);
  const stbi_uc* src = px.get();
  for (std::size_t i = 0; i < img.pixels.size(); ++i)
    img.pixels[i] = {to_linear[src[3 * i]], to_linear[src[3 * i + 1]], to_linear[src[3 * i + 2]]};
  return img;
}

// Radiance .hdr (RGBE) through stb_image's float loader: linear values as stored.
Image decode_hdr(const Bytes& data) {
  if (data.size() > std::size_t(std::numeric_limits<int>::max())) fail("file too large");
  stbi_set_flip_vertically_on_load_thread(0);
  const auto* bytes = reinterpret_cast<const stbi_uc*>(data.data());
  if (!stbi_is_hdr_from_memory(bytes, int(data.size()))) fail("not a Radiance HDR file");
  int w = 0, h = 0, n = 0;
  if (stbi_info_from_memory(bytes, int(data.size()), &w, &h, &n)) check_size(w, h);
  std::unique_ptr<float, decltype(&stbi_image_free)> px(stbi_loadf_from_memory(bytes, int(data.size()), &w, &h, &n, 3),
                                                       &stbi_image_free);
  if (!px) {
    const char* reason = stbi_failure_reason();
    fail(fmt::format("stb_image: {}", reason ? reason : "decoding failed"));
  }
  check_size(w, h);
  Image img(w, h);
  const float* src = px.get();
  for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = {src[3 * i], src[3 * i + 1], src[3 * i + 2]};
  return img;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Public entry points

std::size_t write_image(const fs::path& path, const Image& img, const ImageWriteOptions& opt) {
  const std::string ext = lower_extension(path);
  if (ext != ".exr" && ext != ".pfm" && ext != ".png")
    throw_user_error("{}: unknown image format '{}' (use .exr, .pfm or .png)", path.string(), ext);
  if (img.width <= 0 || img.height <= 0)
    throw_user_error("{}: cannot write: the image is empty ({}x{})", path.string(), img.width, img.height);
  CANDELA_CHECK(img.pixels.size() == std::size_t(img.width) * std::size_t(img.height));

  // Replace non-finite pixels by black
  std::vector<Vec3f> px = img.pixels;
  std::size_t replaced = 0;
  for (Vec3f& p : px)
    if (!is_finite(p)) {
      p = Vec3f(0);
      ++replaced;
    }

  Bytes bytes;
  try {
    bytes = ext == ".exr" ? encode_exr(img, px, path.filename().string())
                  : ext == ".pfm" ? encode_pfm(img, px)
                                  : encode_png(img, px, opt.exposure);
  } catch (const std::exception& e) {
    throw_user_error("{}: cannot write: {}", path.string(), one_line(e.what()));
  }
  write_file_atomic(path, std::string_view(bytes.data(), bytes.size()));  // throws its own UserError
  return replaced;
}

Image read_image(const fs::path& path) {
  const std::string ext = lower_extension(path);
  const bool stb = ext == ".png" || ext == ".jpg" || ext == ".jpeg";
  if (ext != ".exr" && ext != ".pfm" && ext != ".hdr" && !stb)
    throw_user_error("{}: unknown image format '{}' (use .exr, .pfm, .hdr, .png or .jpg)", path.string(), ext);
  try {
    const Bytes data = read_file(path);
    if (data.empty()) fail("empty file");
    return ext == ".exr"   ? decode_exr(data, path.filename().string())
           : ext == ".pfm" ? decode_pfm(data)
           : ext == ".hdr" ? decode_hdr(data)
                           : decode_stb(data);
  } catch (const std::exception& e) {
    throw_user_error("{}: cannot read image: {}", path.string(), one_line(e.what()));
  }
}

}  // namespace candela

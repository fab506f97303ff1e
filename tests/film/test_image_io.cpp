// Image files: bit-exact float round trips, orientation, PNG encoding, non-finite pixels, atomic writes
// and clean errors on bad input.
#include "film/image.h"

#include "core/error.h"
#include "support/test_support.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfRgbaFile.h>
#include <gtest/gtest.h>
#include <stb_image_write.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace candela {
namespace {

namespace fs = std::filesystem;

// Distinct, non-round values (negative, tiny, large) so that any swap, flip or rounding shows.
Image test_image(int w, int h) {
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img.at(x, y) = {float(x) + 0.1234567f * float(y), std::sin(float(x * h + y) + 1.0f) * 1000.0f,
                      -1.0f / float(1 + x + 3 * y) * 1e-30f};
  img.at(0, 0) = {1.0f, 2.0f, 3.0f};  // orientation marker: top-left
  return img;
}

void expect_bit_exact(const Image& a, const Image& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  ASSERT_EQ(a.pixels.size(), b.pixels.size());
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x)
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(std::bit_cast<std::uint32_t>(a.at(x, y)[c]), std::bit_cast<std::uint32_t>(b.at(x, y)[c]))
            << "pixel (" << x << ", " << y << ") channel " << c;
}

std::vector<char> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

std::string le_float(float v) {
  auto bits = std::bit_cast<std::uint32_t>(v);
  std::string s;
  for (int i = 0; i < 4; ++i) s.push_back(char((bits >> (8 * i)) & 0xff));
  return s;
}

std::string be_float(float v) {
  std::string s = le_float(v);
  return {s.rbegin(), s.rend()};
}

// Names in dir that look like our temporaries.
std::vector<std::string> temp_files(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp-") != std::string::npos) names.push_back(e.path().filename());
  return names;
}

// The UserError message of f(), or "" if it did not throw one.
template <typename F>
std::string user_error(F&& f) {
  try {
    f();
  } catch (const UserError& e) {
    return e.what();
  }
  return "";
}

// ---------------------------------------------------------------------------------------------------
// Round trips

TEST(ImageIo, ExrRoundTripIsBitExact) {
  fs::path dir = test::temp_dir("film");
  Image img = test_image(7, 5);
  EXPECT_EQ(write_image(dir / "a.exr", img), 0u);
  Image back = read_image(dir / "a.exr");
  expect_bit_exact(img, back);
  EXPECT_EQ(back.at(0, 0), Vec3f(1, 2, 3));  // top-left stays top-left
  EXPECT_TRUE(temp_files(dir).empty());
}

TEST(ImageIo, PfmRoundTripIsBitExact) {
  fs::path dir = test::temp_dir("film");
  Image img = test_image(7, 5);
  EXPECT_EQ(write_image(dir / "a.pfm", img), 0u);
  Image back = read_image(dir / "a.pfm");
  expect_bit_exact(img, back);
  EXPECT_EQ(back.at(0, 0), Vec3f(1, 2, 3));
}

TEST(ImageIo, UppercaseExtensionIsAccepted) {
  fs::path dir = test::temp_dir("film");
  Image img = test_image(3, 2);
  write_image(dir / "a.PFM", img);
  expect_bit_exact(img, read_image(dir / "a.PFM"));
}

TEST(ImageIo, PfmFileStoresBottomRowFirstLittleEndian) {
  fs::path dir = test::temp_dir("film");
  Image img = test_image(7, 5);
  write_image(dir / "a.pfm", img);
  std::vector<char> bytes = read_bytes(dir / "a.pfm");
  const std::string header = "PF\n7 5\n-1.0\n";
  ASSERT_EQ(bytes.size(), header.size() + 7 * 5 * 12);
  EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + std::ptrdiff_t(header.size())), header);
  // The first row in the file is the bottom row of the image; the last is the top row.
  for (int x = 0; x < 7; ++x)
    for (int c = 0; c < 3; ++c) {
      std::size_t first = header.size() + std::size_t(x * 3 + c) * 4;
      std::size_t last = header.size() + std::size_t(4 * 7 * 3 + x * 3 + c) * 4;
      EXPECT_EQ(std::string(bytes.data() + first, 4), le_float(img.at(x, 4)[c]));
      EXPECT_EQ(std::string(bytes.data() + last, 4), le_float(img.at(x, 0)[c]));
    }
}

TEST(ImageIo, PfmReadsGreyscaleBigEndianAndScale) {
  fs::path dir = test::temp_dir("film");
  // Greyscale, big-endian (positive scale), 2x2: file rows are bottom (3, 4) then top (1, 2).
  write_bytes(dir / "grey.pfm", "Pf\n2 2\n1.0\n" + be_float(3) + be_float(4) + be_float(1) + be_float(2));
  Image grey = read_image(dir / "grey.pfm");
  ASSERT_EQ(grey.width, 2);
  ASSERT_EQ(grey.height, 2);
  EXPECT_EQ(grey.at(0, 0), Vec3f(1));
  EXPECT_EQ(grey.at(1, 0), Vec3f(2));
  EXPECT_EQ(grey.at(0, 1), Vec3f(3));
  EXPECT_EQ(grey.at(1, 1), Vec3f(4));
  // Colour, little-endian, |scale| = 2 multiplies the values; header fields split by other whitespace.
  write_bytes(dir / "scaled.pfm", "PF 1\t1\r\n-2.0\n" + le_float(0.5f) + le_float(1) + le_float(-3));
  EXPECT_EQ(read_image(dir / "scaled.pfm").at(0, 0), Vec3f(1, 2, -6));
}

TEST(ImageIo, ExrReadsHalfRgbaAndGreyscale) {
  fs::path dir = test::temp_dir("film");
  // Half RGBA with a data window not at the origin: the image is the data window.
  {
    Imath::Box2i window({0, 0}, {9, 9}), data({4, 6}, {6, 7});  // 3x2
    Imf::Header header(window, data);
    Imf::RgbaOutputFile out((dir / "half.exr").c_str(), header, Imf::WRITE_RGBA);
    std::vector<Imf::Rgba> px(6);
    for (int i = 0; i < 6; ++i) px[std::size_t(i)] = Imf::Rgba(0.5f * float(i), -1.25f, 2.0f, 0.25f);
    out.setFrameBuffer(px.data() - 4 - 6 * 3, 1, 3);
    out.writePixels(2);
  }
  Image half = read_image(dir / "half.exr");
  ASSERT_EQ(half.width, 3);
  ASSERT_EQ(half.height, 2);
  EXPECT_EQ(half.at(0, 0), Vec3f(0, -1.25f, 2));
  EXPECT_EQ(half.at(2, 1), Vec3f(2.5f, -1.25f, 2));

  // Float greyscale: Y only, replicated to RGB.
  {
    Imf::Header header(2, 1);
    header.channels().insert("Y", Imf::Channel(Imf::FLOAT));
    float y[2] = {0.75f, 8.0f};
    Imf::FrameBuffer fb;
    fb.insert("Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(y), sizeof(float), 2 * sizeof(float)));
    Imf::OutputFile out((dir / "grey.exr").c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(1);
  }
  Image grey = read_image(dir / "grey.exr");
  EXPECT_EQ(grey.at(0, 0), Vec3f(0.75f));
  EXPECT_EQ(grey.at(1, 0), Vec3f(8.0f));
}

TEST(ImageIo, PngRoundTripWithinOneLevelAndExposureDoubles) {
  fs::path dir = test::temp_dir("film");
  Image img(6, 3);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) {
    float t = float(i) / float(img.pixels.size() - 1);
    img.pixels[i] = {t, 1 - t, t * t};
  }
  img.at(0, 0) = {1, 0, 0};  // orientation marker
  write_image(dir / "a.png", img);
  Image back = read_image(dir / "a.png");
  ASSERT_EQ(back.width, 6);
  ASSERT_EQ(back.height, 3);
  EXPECT_EQ(back.at(0, 0), Vec3f(1, 0, 0));
  for (std::size_t i = 0; i < img.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c)
      EXPECT_LE(std::abs(linear_to_srgb(back.pixels[i][c]) - linear_to_srgb(img.pixels[i][c])),
                0.5f / 255 + 1e-5f);

  // Exposure +1 doubles: half the radiance at +1 stop writes the same file as the original at 0.
  Image halved = img;
  for (Vec3f& p : halved.pixels) p *= 0.5f;
  write_image(dir / "b.png", halved, {.exposure = 1});
  EXPECT_EQ(read_bytes(dir / "a.png"), read_bytes(dir / "b.png"));

  // Values outside [0, 1] are clamped.
  Image bright(1, 1, Vec3f(5, -1, 0.5f));
  write_image(dir / "c.png", bright);
  Vec3f c = read_image(dir / "c.png").at(0, 0);
  EXPECT_EQ(c.x, 1.0f);
  EXPECT_EQ(c.y, 0.0f);
  EXPECT_NEAR(c.z, 0.5f, 0.005f);
}

TEST(ImageIo, SrgbTransferFunctionsAreInverse) {
  for (int i = 0; i <= 100; ++i) {
    float v = float(i) / 100;
    EXPECT_NEAR(srgb_to_linear(linear_to_srgb(v)), v, 1e-6f);
  }
  EXPECT_NEAR(linear_to_srgb(0.5f), 0.735357f, 1e-5f);
  EXPECT_FLOAT_EQ(linear_to_srgb(1), 1);
}

TEST(ImageIo, ReadsJpeg) {
  fs::path dir = test::temp_dir("film");
  std::vector<unsigned char> grey(8 * 8 * 3, 188);  // sRGB 188/255 ~ linear 0.5
  ASSERT_NE(stbi_write_jpg((dir / "a.jpg").c_str(), 8, 8, 3, grey.data(), 95), 0);
  Image img = read_image(dir / "a.jpg");
  ASSERT_EQ(img.width, 8);
  EXPECT_NEAR(img.at(3, 3).y, 0.5f, 0.02f);
}

// ---------------------------------------------------------------------------------------------------
// Non-finite pixels

TEST(ImageIo, NonFinitePixelsAreWrittenAsZeroAndCounted) {
  fs::path dir = test::temp_dir("film");
  Image img = test_image(4, 3);
  img.at(1, 0).y = std::nanf("");
  img.at(2, 1).x = kInfinity;
  img.at(3, 2).z = -kInfinity;
  for (const char* name : {"a.exr", "a.pfm", "a.png"}) {
    SCOPED_TRACE(name);
    EXPECT_EQ(write_image(dir / name, img), 3u);
    Image back = read_image(dir / name);
    EXPECT_EQ(back.at(1, 0), Vec3f(0));
    EXPECT_EQ(back.at(2, 1), Vec3f(0));
    EXPECT_EQ(back.at(3, 2), Vec3f(0));
    for (const Vec3f& p : back.pixels) EXPECT_TRUE(is_finite(p));
  }
  Image exr = read_image(dir / "a.exr");
  EXPECT_EQ(exr.at(0, 0), img.at(0, 0));  // the rest is untouched
  EXPECT_TRUE(std::isnan(img.at(1, 0).y));  // the input is untouched
}

// ---------------------------------------------------------------------------------------------------
// Atomic writes

TEST(ImageIo, OverwriteReplacesFileAndLeavesNoTemporary) {
  fs::path dir = test::temp_dir("film");
  write_image(dir / "a.pfm", Image(2, 2, Vec3f(1)));
  write_image(dir / "a.pfm", Image(3, 1, Vec3f(2)));
  Image back = read_image(dir / "a.pfm");
  EXPECT_EQ(back.width, 3);
  EXPECT_EQ(back.at(2, 0), Vec3f(2));
  EXPECT_TRUE(temp_files(dir).empty());
}

TEST(ImageIo, WriteToMissingDirectoryFails) {
  fs::path dir = test::temp_dir("film");
  fs::path target = dir / "missing" / "a.exr";
  std::string msg = user_error([&] { write_image(target, test_image(2, 2)); });
  EXPECT_EQ(msg.rfind(target.string() + ": cannot write: ", 0), 0u) << msg;
  EXPECT_FALSE(fs::exists(dir / "missing"));
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(ImageIo, FailedRenameRemovesTemporary) {
  // The target is a directory: the temporary is written completely, the rename fails.
  fs::path dir = test::temp_dir("film");
  for (const char* name : {"a.exr", "a.pfm", "a.png"}) {
    fs::create_directory(dir / name);
    std::string msg = user_error([&] { write_image(dir / name, test_image(2, 2)); });
    EXPECT_EQ(msg.rfind((dir / name).string() + ": cannot write: ", 0), 0u) << msg;
    EXPECT_TRUE(fs::is_directory(dir / name));
  }
  EXPECT_TRUE(temp_files(dir).empty());
}

TEST(ImageIo, WriteIntoReadOnlyDirectoryFailsAndKeepsOldFile) {
  fs::path dir = test::temp_dir("film");
  write_image(dir / "a.pfm", Image(2, 2, Vec3f(1)));
  const std::vector<char> before = read_bytes(dir / "a.pfm");
  fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec);
  if (::access(dir.c_str(), W_OK) == 0) {  // root ignores permissions
    fs::permissions(dir, fs::perms::owner_all);
    GTEST_SKIP() << "directory permissions are not enforced for this user";
  }
  std::string msg = user_error([&] { write_image(dir / "a.pfm", Image(3, 3, Vec3f(5))); });
  fs::permissions(dir, fs::perms::owner_all);
  EXPECT_EQ(msg.rfind((dir / "a.pfm").string() + ": cannot write: ", 0), 0u) << msg;
  EXPECT_EQ(read_bytes(dir / "a.pfm"), before);
  EXPECT_TRUE(temp_files(dir).empty());
}

TEST(ImageIo, EmptyImageIsRejected) {
  fs::path dir = test::temp_dir("film");
  std::string msg = user_error([&] { write_image(dir / "a.exr", Image()); });
  EXPECT_NE(msg.find("cannot write: the image is empty (0x0)"), std::string::npos) << msg;
  EXPECT_TRUE(fs::is_empty(dir));
}

// ---------------------------------------------------------------------------------------------------
// Errors

TEST(ImageIo, UnknownExtension) {
  fs::path dir = test::temp_dir("film");
  EXPECT_EQ(user_error([&] { write_image(dir / "a.xyz", test_image(2, 2)); }),
            (dir / "a.xyz").string() + ": unknown image format '.xyz' (use .exr, .pfm or .png)");
  EXPECT_EQ(user_error([&] { read_image(dir / "a.xyz"); }),
            (dir / "a.xyz").string() + ": unknown image format '.xyz' (use .exr, .pfm, .hdr, .png or .jpg)");
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(ImageIo, MissingFile) {
  fs::path p = test::temp_dir("film") / "nothing.exr";
  EXPECT_EQ(user_error([&] { read_image(p); }),
            p.string() + ": cannot read image: No such file or directory");
}

TEST(ImageIo, BadInputsGiveUserErrors) {
  fs::path dir = test::temp_dir("film");
  write_image(dir / "good.exr", test_image(7, 5));
  write_image(dir / "good.png", test_image(7, 5));
  const std::vector<char> exr = read_bytes(dir / "good.exr");
  const std::vector<char> png = read_bytes(dir / "good.png");
  std::string garbage;
  for (int i = 0; i < 4096; ++i) garbage.push_back(char((i * 7919 + 13) % 251));

  struct Case {
    const char* name;
    std::string bytes;
  };
  const Case cases[] = {
      {"empty.exr", ""},
      {"empty.pfm", ""},
      {"empty.png", ""},
      {"garbage.exr", garbage},
      {"magic.exr", std::string("\x76\x2f\x31\x01\x02\x00\x00\x00", 8) + garbage},  // EXR magic, bad header
      {"truncated.exr", std::string(exr.begin(), exr.begin() + std::ptrdiff_t(exr.size() / 2))},
      {"header_only.exr", std::string(exr.begin(), exr.begin() + 400)},
      {"garbage.pfm", garbage},
      {"truncated.pfm", "PF\n7 5\n-1.0\n" + std::string(100, '\0')},
      {"no_data.pfm", "PF\n7 5\n-1.0"},
      {"bad_width.pfm", "PF\n7x 5\n-1.0\n" + std::string(420, '\0')},
      {"zero_scale.pfm", "PF\n1 1\n0\n" + std::string(12, '\0')},
      {"negative.pfm", "PF\n-1 1\n-1\n" + std::string(12, '\0')},
      {"huge.pfm", "PF\n99999999 99999999\n-1\n" + std::string(12, '\0')},
      {"garbage.png", garbage},
      {"truncated.png", std::string(png.begin(), png.begin() + std::ptrdiff_t(png.size() / 2))},
      {"garbage.jpg", garbage},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    write_bytes(dir / c.name, c.bytes);
    std::string msg = user_error([&] { read_image(dir / c.name); });
    EXPECT_EQ(msg.rfind((dir / c.name).string() + ": cannot read image: ", 0), 0u) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
  // A directory is not an image either.
  fs::create_directory(dir / "dir.pfm");
  EXPECT_NE(user_error([&] { read_image(dir / "dir.pfm"); }).find("not a regular file"), std::string::npos);
}

}  // namespace
}  // namespace candela

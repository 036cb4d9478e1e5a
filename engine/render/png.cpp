#include "engine/render/png.hpp"

#include <fstream>
#include <iterator>

#include <stb_image.h>
#include <stb_image_write.h>

#include "arap/file_io.hpp"

namespace engine::render {

namespace {

void appendBytes(void* context, void* data, int size) {
  auto* out = static_cast<std::string*>(context);
  out->append(static_cast<const char*>(data), static_cast<std::size_t>(size));
}

}  // namespace

std::string encodePng(const RgbaImage& image) {
  std::string out;
  const int ok = stbi_write_png_to_func(&appendBytes, &out, int(image.width), int(image.height), 4,
                                        image.pixels.data(), int(image.width * 4));
  if (!ok) out.clear();
  return out;
}

arap::Result<void> writePng(const std::filesystem::path& path, const RgbaImage& image) {
  if (image.width == 0 || image.height == 0 ||
      image.pixels.size() != std::size_t(image.width) * image.height * 4)
    return arap::makeError(path.string() + ": no image to write");
  const std::string bytes = encodePng(image);
  if (bytes.empty()) return arap::makeError(path.string() + ": PNG encoding failed");
  return arap::writeFileAtomically(path, bytes);
}

arap::Result<RgbaImage> readPng(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return arap::makeError(path.string() + ": cannot open");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  int w = 0, h = 0, channels = 0;
  stbi_uc* data = stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(bytes.data()),
                                        int(bytes.size()), &w, &h, &channels, 4);
  if (!data) return arap::makeError(path.string() + ": " + stbi_failure_reason());
  RgbaImage image{std::uint32_t(w), std::uint32_t(h), {}};
  image.pixels.assign(data, data + std::size_t(w) * h * 4);
  stbi_image_free(data);
  return image;
}

}  // namespace engine::render

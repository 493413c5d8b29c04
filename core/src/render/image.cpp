#include "isocorr/render/image.h"

#include <png.h>

#include <cstdio>
#include <memory>

namespace isocorr {

Status write_png(const Image& image, const std::filesystem::path& path) {
  if (image.width == 0 || image.height == 0 || image.pixels.size() != image.width * image.height) {
    return invalid_argument("cannot write an empty image");
  }
  const std::string name = path.string();
  std::unique_ptr<FILE, int (*)(FILE*)> file(std::fopen(name.c_str(), "wb"), &std::fclose);
  if (!file) return Error{ErrorCode::kIo, name + ": cannot open for writing"};
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) return Error{ErrorCode::kResourceExhausted, "libpng: cannot create a writer"};
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    return Error{ErrorCode::kResourceExhausted, "libpng: cannot create a writer"};
  }
  // libpng reports errors by longjmp; nothing with a destructor lives between here and the end.
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return Error{ErrorCode::kIo, name + ": write error"};
  }
  png_init_io(png, file.get());
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (std::size_t y = 0; y < image.height; ++y) {
    auto* row = const_cast<png_bytep>(reinterpret_cast<const png_byte*>(image.pixels.data() + y * image.width));
    png_write_row(png, row);
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fflush(file.get()) != 0) return Error{ErrorCode::kIo, name + ": write error"};
  return Ok{};
}

}  // namespace isocorr

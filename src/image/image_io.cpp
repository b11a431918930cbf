// PNG (libpng) and NPY output, NPY input, image differences.
#include <png.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>

#include "io/input_file.hpp"
#include "io/output_file.hpp"
#include "tetvr/image.hpp"
#include "tetvr/types.hpp"

namespace tetvr {

namespace {
std::string reason() { return errno ? std::string(" (") + std::strerror(errno) + ")" : std::string(); }

void writePngFile(const std::string& path, const std::string& shown, int w, int h, const std::vector<unsigned char>& rgb) {
  errno = 0;
  FILE* fp = std::fopen(path.c_str(), "wb");
  if (!fp) throw IoError(shown + ": cannot write PNG" + reason());
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (!png || !info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(fp);
    throw IoError(shown + ": PNG write failed" + reason());
  }
  png_init_io(png, fp);
  png_set_IHDR(png, info, png_uint_32(w), png_uint_32(h), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < h; ++y) png_write_row(png, const_cast<png_bytep>(rgb.data() + size_t(y) * size_t(w) * 3));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  // A full disk shows only when the buffered bytes go out.
  const bool bad = std::fflush(fp) != 0 || std::ferror(fp);
  if (std::fclose(fp) != 0 || bad) throw IoError(shown + ": PNG write failed" + reason());
}
}  // namespace

void writePngRgb(const std::string& path, int w, int h, const std::vector<unsigned char>& rgb) {
  io::writeAtomically(path, [&](const std::string& target) { writePngFile(target, path, w, h, rgb); });
}

void writePng(const std::string& path, const Image& img, const std::array<double, 3>& bg) {
  writePngRgb(path, img.width, img.height, compositeRgb8(img, bg));
}

void writeNpy(const std::string& path, const Image& img) {
  writeNpyFloats(path, img.rgba, {img.height, img.width, 4});
}

void writeNpyFloats(const std::string& path, const std::vector<float>& data, const std::vector<long>& shape) {
  io::writeAtomically(path, [&](const std::string& target) {
  errno = 0;
  std::ofstream out(target, std::ios::binary);
  if (!out) throw IoError(path + ": cannot write NPY" + reason());
  std::string dims;
  for (long d : shape) dims += std::to_string(d) + ", ";
  dims.resize(dims.size() - (shape.size() > 1 ? 2 : 1));  // "(H, W)", "(H, W, 4)"; one axis keeps its comma: "(N,)"
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + dims + "), }";
  size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header.push_back('\n');
  uint16_t hl = uint16_t(header.size());
  out.write("\x93NUMPY\x01\x00", 8);
  out.write(reinterpret_cast<const char*>(&hl), 2);
  out << header;
  out.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size() * 4));
  out.flush();
  out.close();
  if (!out) throw IoError(path + ": NPY write failed" + reason());
  });
}

Image readNpy(const std::string& path) {
  std::vector<long> dims;
  std::vector<float> v = readNpyFloats(path, dims);
  if (dims.size() != 3 || dims[2] != 4) throw InputError(path + ": NPY shape must be (H, W, 4)");
  Image img{int(dims[1]), int(dims[0])};
  img.rgba = std::move(v);
  return img;
}

std::vector<float> readNpyFloats(const std::string& path, std::vector<long>& dims) {
  io::InputFile in(path, "NPY file");  // a regular file only (io/input_file.hpp)
  // Every size in the header is checked against the bytes the file holds
  // before anything is allocated.
  const uint64_t fileSize = in.size();
  if (fileSize < 10) throw InputError(path + ": not an NPY file");
  char magic[8];
  in.readAt(0, magic, 8);
  if (std::memcmp(magic, "\x93NUMPY", 6) != 0) throw InputError(path + ": not an NPY file");
  uint32_t hl = 0;
  uint64_t at = 10;
  if (magic[6] == 1) {
    uint16_t s;
    in.readAt(8, &s, 2);
    hl = s;
  } else {
    if (fileSize < 12) throw InputError(path + ": truncated NPY header");
    in.readAt(8, &hl, 4);
    at = 12;
  }
  if (hl > fileSize) throw InputError(path + ": NPY header of " + std::to_string(hl) + " bytes in a file of " + std::to_string(fileSize));
  if (hl > fileSize - at) throw InputError(path + ": truncated NPY header");
  std::string header(hl, '\0');
  in.readAt(at, header.data(), hl);
  at += hl;
  if (header.find("'<f4'") == std::string::npos) throw InputError(path + ": NPY dtype must be little-endian float32");
  if (header.find("'fortran_order': True") != std::string::npos) throw InputError(path + ": Fortran-ordered NPY not supported");
  auto sp = header.find("'shape':");
  auto lp = header.find('(', sp), rp = header.find(')', sp);
  if (sp == std::string::npos || lp == std::string::npos || rp == std::string::npos) throw InputError(path + ": NPY has no shape");
  dims.clear();
  std::string s = header.substr(lp + 1, rp - lp - 1);
  for (size_t p = 0; p < s.size();) {
    while (p < s.size() && !std::isdigit((unsigned char)s[p])) ++p;
    if (p >= s.size()) break;
    size_t q = p;
    while (q < s.size() && std::isdigit((unsigned char)s[q])) ++q;
    if (q - p > 9) throw InputError(path + ": NPY shape too large");
    dims.push_back(std::stol(s.substr(p, q - p)));
    p = q;
  }
  std::string shape;
  uint64_t count = 1;
  for (long d : dims) {
    if (d <= 0 || d > 65536) throw InputError(path + ": NPY shape (" + s + "): each axis must be 1 to 65536");
    count *= uint64_t(d);
    shape += (shape.empty() ? "" : ", ") + std::to_string(d);
  }
  if (dims.empty() || dims.size() > 3) throw InputError(path + ": NPY shape (" + s + "): expected 1 to 3 axes");
  const uint64_t bytes = count * 4;
  if (bytes > fileSize - std::min(fileSize, at))
    throw InputError(path + ": NPY shape (" + shape + ") needs " + std::to_string(bytes) + " bytes, the file holds " +
                     std::to_string(fileSize - std::min(fileSize, at)));
  std::vector<float> v(count);
  in.readAt(at, v.data(), bytes);
  return v;
}

ImageDiff diffImages(const Image& a, const Image& b, double threshold) {
  if (a.width != b.width || a.height != b.height)
    throw InputError("images differ in size: " + std::to_string(a.width) + "x" + std::to_string(a.height) + " vs " +
                     std::to_string(b.width) + "x" + std::to_string(b.height));
  ImageDiff d;
  double sum = 0, sq = 0;
  size_t n = a.rgba.size();
  for (size_t p = 0; p < n; p += 4) {
    double pm = 0;
    for (size_t c = 0; c < 4; ++c) {
      double e = std::fabs(double(a.rgba[p + c]) - double(b.rgba[p + c]));
      if (!std::isfinite(e)) e = 1e30;
      pm = std::max(pm, e);
      sum += e;
      sq += e * e;
    }
    d.maxAbs = std::max(d.maxAbs, pm);
    if (pm > threshold) ++d.pixelsOver;
  }
  d.meanAbs = n ? sum / double(n) : 0;
  double mse = n ? sq / double(n) : 0;
  d.rmse = std::sqrt(mse);
  d.psnr = mse > 0 ? 10.0 * std::log10(1.0 / mse) : INFINITY;
  return d;
}

void writeDiffPng(const std::string& path, const Image& a, const Image& b, double scale) {
  std::vector<unsigned char> rgb(size_t(a.width) * size_t(a.height) * 3);
  for (size_t i = 0; i < size_t(a.width) * size_t(a.height); ++i) {
    double m = 0;
    for (size_t c = 0; c < 4; ++c) m = std::max(m, std::fabs(double(a.rgba[i * 4 + c]) - double(b.rgba[i * 4 + c])));
    double t = std::clamp(scale > 0 ? m / scale : 0.0, 0.0, 1.0);
    // black -> red -> yellow -> white
    rgb[i * 3] = (unsigned char)std::lround(255 * std::min(1.0, 3 * t));
    rgb[i * 3 + 1] = (unsigned char)std::lround(255 * std::clamp(3 * t - 1, 0.0, 1.0));
    rgb[i * 3 + 2] = (unsigned char)std::lround(255 * std::clamp(3 * t - 2, 0.0, 1.0));
  }
  writePngRgb(path, a.width, a.height, rgb);
}

}  // namespace tetvr

#include "npy.h"

namespace glint::app {

namespace {
void header(std::FILE* f, const std::vector<std::size_t>& shape, const char* descr) {
  std::string dict = std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': (";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    dict += std::to_string(shape[i]);
    if (shape.size() == 1 || i + 1 < shape.size()) dict += ",";
    if (i + 1 < shape.size()) dict += " ";
  }
  dict += "), }";
  // magic (6) + version (2) + header length (2) + dict + padding + '\n' divisible by 64.
  std::size_t total = 10 + dict.size() + 1;
  const std::size_t pad = (64 - total % 64) % 64;
  dict.append(pad, ' ');
  dict += '\n';
  const unsigned char magic[8] = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0};
  std::fwrite(magic, 1, 8, f);
  const auto len = static_cast<std::uint16_t>(dict.size());
  const unsigned char lenBytes[2] = {static_cast<unsigned char>(len & 0xff), static_cast<unsigned char>(len >> 8)};
  std::fwrite(lenBytes, 1, 2, f);
  std::fwrite(dict.data(), 1, dict.size(), f);
}
std::size_t count(const std::vector<std::size_t>& shape) {
  std::size_t n = 1;
  for (auto s : shape) n *= s;
  return n;
}
}  // namespace

void writeNpy(std::FILE* f, const std::vector<std::size_t>& shape, const double* data) {
  header(f, shape, "<f8");
  std::fwrite(data, sizeof(double), count(shape), f);
}

void writeNpy(std::FILE* f, const std::vector<std::size_t>& shape, const std::int64_t* data) {
  header(f, shape, "<i8");
  std::fwrite(data, sizeof(std::int64_t), count(shape), f);
}

}  // namespace glint::app

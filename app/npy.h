#pragma once
// Minimal writer of NumPy .npy files (format version 1.0): little-endian float64 or int64,
// C order. Written through writeFileAtomically by the callers.
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace glint::app {

void writeNpy(std::FILE* f, const std::vector<std::size_t>& shape, const double* data);
void writeNpy(std::FILE* f, const std::vector<std::size_t>& shape, const std::int64_t* data);

}  // namespace glint::app

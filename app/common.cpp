#include "common.h"

#include <openssl/evp.h>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <unistd.h>

#include "glint/optics/error.h"
#include "glint/scenes/scene_parser.h"

namespace glint::app {

void SceneArgs::add(CLI::App& cmd) {
  cmd.add_option("SCENE", scene, "Scene file (TOML, docs/scene-format.md)")->required();
  cmd.add_option("--set", overrides, "Override a scene value: KEY=VALUE, VALUE a TOML value (repeatable)")
      ->expected(1)
      ->take_all();
}

scenes::SceneDesc SceneArgs::load() const {
  scenes::SceneDesc d = scenes::parseSceneFile(scene, overrides);
  printWarnings(d.warnings);
  return d;
}

void printWarnings(const std::vector<std::string>& warnings) {
  for (const auto& w : warnings) std::cerr << "warning: " << w << "\n";
}

void writeFileAtomically(const std::string& path, const std::function<void(std::FILE*)>& body) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path tmp = target.parent_path() / ("." + target.filename().string() + ".tmp." + std::to_string(::getpid()));
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw InputError(path + ": cannot open for writing");
  try {
    body(f);
  } catch (...) {
    std::fclose(f);
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  const bool ok = std::fflush(f) == 0 && ::fsync(fileno(f)) == 0;
  if (std::fclose(f) != 0 || !ok) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw std::runtime_error(path + ": write failed");
  }
  fs::rename(tmp, target);
}

std::string sha256File(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open");
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    EVP_DigestUpdate(ctx, buf, static_cast<std::size_t>(in.gcount()));
  }
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx, md, &len);
  EVP_MD_CTX_free(ctx);
  static const char* hex = "0123456789abcdef";
  std::string s;
  for (unsigned i = 0; i < len; ++i) {
    s += hex[md[i] >> 4];
    s += hex[md[i] & 15];
  }
  return s;
}

std::string utcNowIso8601() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string glintVersion() { return GLINT_VERSION; }


// A progress bar on stderr for runs longer than two seconds, only when stderr is a terminal.
ProgressFn progressBar() {
  if (!::isatty(STDERR_FILENO)) return {};
  const auto start = std::make_shared<std::chrono::steady_clock::time_point>(std::chrono::steady_clock::now());
  const auto last = std::make_shared<double>(-1.0);
  return [start, last](std::size_t done, std::size_t total) {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - *start).count();
    if (t < 2.0 || (t - *last < 0.2 && done < total)) return;
    *last = t;
    const double rate = double(done) / t, eta = rate > 0 ? double(total - done) / rate : 0.0;
    const int width = 30, filled = int(width * double(done) / double(total));
    std::fprintf(stderr, "\r[%s%s] %zu/%zu positions, %.3g positions/s, ETA %.0f s   ", std::string(std::size_t(filled), '#').c_str(),
                 std::string(std::size_t(width - filled), '.').c_str(), done, total, rate, eta);
    if (done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  };
}

}  // namespace glint::app

#include "cli.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "glint/scenes/scene_parser.h"
#include "glint/studies/array.h"
#include "glint/studies/files.h"

namespace glint::app {

void SceneArgs::add(CLI::App& cmd) {
  cmd.add_option("SCENE", scene, "Scene file (TOML, docs/scene-format.md)")->required();
  cmd.add_option("--set", overrides, "Override a scene value: KEY=VALUE, VALUE a TOML value (repeatable)")
      ->expected(1)
      ->take_all();
  cmd.add_flag("--allow-overlap", allowOverlap,
               "Run even where the object cuts the sensor plane at a sweep position (a warning instead of an input error)");
}

scenes::SceneDesc SceneArgs::load() const {
  scenes::SceneDesc d = scenes::parseSceneFile(scene, overrides);
  for (auto& w : studies::checkClearance(d, allowOverlap)) d.warnings.push_back(std::move(w));
  printWarnings(d.warnings);
  return d;
}

void addThreads(CLI::App& cmd, int& threads) {
  cmd.add_option("--threads", threads, "Threads (0: all); the output does not depend on it")
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            try {
              std::size_t used = 0;
              const long v = std::stol(s, &used);
              if (used == s.size() && v >= 0 && v <= 4096) return "";
            } catch (const std::exception&) {
            }
            return "must be 0 (every hardware thread) or a thread count up to 4096 (got " + s + ")";
          },
          "N>=0"));
}

void addSamples(CLI::App& cmd, std::optional<std::int64_t>& samples, const std::string& what) {
  cmd.add_option("--samples", samples, "Monte Carlo samples per emitter and position (overrides " + what + ")")
      ->check(CLI::Range(std::int64_t(1), std::int64_t(1) << 40));
}

void addQuiet(CLI::App& cmd, bool& quiet) { cmd.add_flag("--quiet", quiet, "No progress output"); }

void addMaxMemory(CLI::App& cmd, std::string& size) {
  cmd.add_option("--max-memory", size, "The memory the run may use, e.g. 8G or 500M (default: GLINT_MAX_MEMORY or 80 % of the machine's)");
}

std::optional<double> maxMemoryOf(const std::string& size) {
  if (size.empty()) return std::nullopt;
  return studies::parseBytes("--max-memory", size);
}

void MethodsArg::add(CLI::App& cmd) {
  cmd.add_option("--methods", names, "Comma list of spheroid, sphere, hanebeck, trilateration, selig, ml; or all")
      ->delimiter(',')
      ->capture_default_str();
  cmd.add_option("--method", alias, "The same as --methods")->delimiter(',')->group("")->excludes("--methods");
}

namespace {
CLI::Validator bound(double lo, bool open) {
  char name[32];
  std::snprintf(name, sizeof name, open ? ">%g" : ">=%g", lo);
  return CLI::Validator(
      [lo, open](std::string& s) -> std::string {
        const std::optional<double> number = studies::finiteNumber(s);
        if (!number) return "must be a finite number (got " + s + ")";
        const double v = *number;
        if (open ? !(v > lo) : !(v >= lo)) {
          char b[64];
          std::snprintf(b, sizeof b, "must be %s %g (got %s)", open ? ">" : ">=", lo, s.c_str());
          return b;
        }
        return "";
      },
      name);
}
}  // namespace

CLI::Validator atLeast(double lo) { return bound(lo, false); }
CLI::Validator above(double lo) { return bound(lo, true); }

void footer(CLI::App& cmd, const std::string& example, const std::string& doc) {
  cmd.footer("\nExample:\n  " + example + "\n\nRead " + doc + " (and `glint help` for every command).");
}

}  // namespace glint::app

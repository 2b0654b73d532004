// libFuzzer harness: the scene parser on arbitrary text, with arbitrary --set
// overrides taken from the input's tail. Bad input must be an InputError, never a crash, a
// hang, a leak or a sanitizer report.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "glint/optics/error.h"
#include "glint/scenes/scene_parser.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  // A line "#set KEY=VALUE" at the end becomes an override.
  if (const auto at = text.rfind("\n#set "); at != std::string::npos) overrides.push_back(text.substr(at + 6));
  try {
    const glint::scenes::SceneDesc d = glint::scenes::parseSceneString(text, "fuzz.toml", overrides);
    (void)d.positions.size();
    if (d.positions.size() > 0) (void)d.positions.at(d.positions.size() - 1);
  } catch (const glint::InputError&) {
  }
  return 0;
}

#pragma once
// Scene file parser (TOML via toml++). The format is documented in docs/scene-format.md.
//
// Every error is an InputError whose message starts with where the value came from:
// "FILE:LINE:COLUMN: " for the scene file, "--set KEY=VALUE: " for an override; it names
// the key by its full dotted path ("object.radius must be > 0 (got -1)"). Unknown keys are
// errors with the nearest valid key suggested.
#include <string>
#include <vector>

#include "glint/scenes/scene_desc.h"

namespace glint::scenes {

// Parse and validate a scene file; `overrides` are "key=value" strings (the value a TOML
// value) applied on top of the file before validation.
SceneDesc parseSceneFile(const std::string& path, const std::vector<std::string>& overrides = {});
// Same, from text (path is used in messages and to resolve relative mesh paths).
SceneDesc parseSceneString(const std::string& text, const std::string& path,
                           const std::vector<std::string>& overrides = {});

// The scene file of `d` (its source text, d.overrides applied) with N = names.size()
// sensors: sensor i's `position` set to positions_m[i] (metres, written in the file's unit);
// extra sensors beyond the file's are copies of its last [[sensors]] table with the new
// name, surplus ones are dropped. As TOML text; comments are not kept. For
// `glint layout optimize --out`.
std::string sceneWithSensors(const SceneDesc& d, const std::vector<std::string>& names, const std::vector<Vec3>& positions_m);

// Levenshtein distance, used to suggest the nearest valid key.
std::size_t editDistance(const std::string& a, const std::string& b);

}  // namespace glint::scenes

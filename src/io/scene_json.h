#pragma once
// The scene file: JSON to SceneDesc and back (docs/scene-format.md lists every field).

#include <string>

#include "core/scene.h"

namespace hairlod::io {

/// Parses scene JSON text. Every field is optional (defaults are SceneDesc's); an unknown
/// field, a wrong type, or a value out of its range throws InputError naming `file`, the
/// field path (e.g. "hair.style.length") and what was expected. Syntax errors name the
/// byte offset.
SceneDesc parseScene(const std::string& text, const std::string& file);
/// Reads a scene file; SceneDesc::source is set to the path, relative paths inside it
/// (head.mesh, body.mesh unless it is "shoulders", hair.file) are resolved against the scene
/// file's folder.
SceneDesc readScene(const std::string& path);
/// Writes every field of the scene as pretty JSON (round-trips through parseScene).
std::string sceneToJson(const SceneDesc& scene);

}  // namespace hairlod::io

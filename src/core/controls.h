#pragma once
// Controls: the per-frame inputs of step(): head motion and wind. A scene supplies
// defaults (Controls::fromScene); the viewer or a host engine may change them each frame.

#include <string>

#include "core/scene.h"

namespace hairlod {

/// How sections choose their level: automatically (paper §7), or all at one level.
enum class LodMode : std::uint8_t { Strands, Clusters, Strips, Auto };
/// Parses "strands|clusters|strips|auto"; returns false for anything else.
inline bool parseLodMode(const std::string& s, LodMode& mode) {
  if (s == "strands")
    mode = LodMode::Strands;
  else if (s == "clusters")
    mode = LodMode::Clusters;
  else if (s == "strips")
    mode = LodMode::Strips;
  else if (s == "auto")
    mode = LodMode::Auto;
  else
    return false;
  return true;
}

struct Controls {
  MotionDesc motion;  // head trajectory, evaluated at any time inside the frame
  WindDesc wind;
  bool wind_enabled = true;
  bool gravity_enabled = true;
  bool head_collision = true;  // keep hair out of the head and body
  bool hair_collision = true;  // push overlapping hair apart
  CameraDesc camera;           // the view level-of-detail selection looks through
  LodMode lod_mode = LodMode::Auto;

  static Controls fromScene(const SceneDesc& s) {
    Controls c;
    c.motion = s.motion;
    c.wind = s.wind;
    c.camera = s.camera;
    if (!parseLodMode(s.simulation.lod, c.lod_mode)) c.lod_mode = LodMode::Auto;
    return c;
  }
};

}  // namespace hairlod

#pragma once
// Controls: the per-frame inputs of step(): head motion and wind. A scene supplies
// defaults (Controls::fromScene); the viewer or a host engine may change them each frame.

#include "core/scene.h"

namespace hairlod {

struct Controls {
  MotionDesc motion;  // head trajectory, evaluated at any time inside the frame
  WindDesc wind;
  bool wind_enabled = true;
  bool gravity_enabled = true;
  bool head_collision = true;  // keep nodes out of the head

  static Controls fromScene(const SceneDesc& s) {
    Controls c;
    c.motion = s.motion;
    c.wind = s.wind;
    return c;
  }
};

}  // namespace hairlod

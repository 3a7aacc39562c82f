#pragma once
// A scene whose coarse levels lie on the head: the default hair at 2000 strands (43 strips),
// wind 3 m/s, and a keyframed shake of 20° (0.8 Hz) for one and a half periods, then the head
// held still from 2 s. Tests of what a switch of level or an export does with hair that has
// sagged onto the head and is swinging use it.
#include "core/scene.h"

namespace hairlod::test {

inline SceneDesc shakenScene() {
  SceneDesc sc;
  sc.hair.strands = 2000;
  sc.hair.strips = 43;
  sc.wind.speed = 3.0f;
  sc.motion.kind = MotionKind::Keyframes;
  const float turn[] = {0.0f, 20.0f, -20.0f, 20.0f, 0.0f};
  for (int k = 0; k < 5; ++k)
    sc.motion.keyframes.push_back(
        {0.3125f * static_cast<float>(k), Vec3(0.0f, turn[k], 0.0f), Vec3::Zero()});
  sc.motion.keyframes.push_back({2.0f, Vec3::Zero(), Vec3::Zero()});
  return sc;
}

}  // namespace hairlod::test

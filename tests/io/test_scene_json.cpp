#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"
#include "io/scene_json.h"

namespace hairlod::io {
namespace {

namespace fs = std::filesystem;

// field-by-field comparison, independent of sceneToJson
void expectSameStyle(const StyleDesc& a, const StyleDesc& b, const std::string& where) {
  SCOPED_TRACE(where);
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.length, b.length);
  EXPECT_EQ(a.length_variation, b.length_variation);
  EXPECT_EQ(a.angle_deg, b.angle_deg);
  EXPECT_EQ(a.period, b.period);
  EXPECT_EQ(a.variation, b.variation);
  EXPECT_EQ(a.lift_deg, b.lift_deg);
  EXPECT_EQ(a.droop, b.droop);
  EXPECT_EQ(a.layer_gap, b.layer_gap);
  EXPECT_EQ(a.jitter_deg, b.jitter_deg);
  EXPECT_EQ(a.smoothness, b.smoothness);
}

void expectSameScene(const SceneDesc& a, const SceneDesc& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.seed, b.seed);
  // head
  EXPECT_EQ(a.head.mesh, b.head.mesh);
  EXPECT_EQ(a.head.scale, b.head.scale);
  EXPECT_EQ(a.head.offset, b.head.offset);
  EXPECT_EQ(a.head.has_ellipsoid, b.head.has_ellipsoid);
  EXPECT_EQ(a.head.ellipsoid_center, b.head.ellipsoid_center);
  EXPECT_EQ(a.head.ellipsoid_radii, b.head.ellipsoid_radii);
  EXPECT_EQ(a.head.hairline_front_deg, b.head.hairline_front_deg);
  EXPECT_EQ(a.head.hairline_side_deg, b.head.hairline_side_deg);
  EXPECT_EQ(a.head.hairline_back_deg, b.head.hairline_back_deg);
  EXPECT_EQ(a.head.part_elevation_deg, b.head.part_elevation_deg);
  // body
  EXPECT_EQ(a.body.mesh, b.body.mesh);
  EXPECT_EQ(a.body.scale, b.body.scale);
  EXPECT_EQ(a.body.offset, b.body.offset);
  // hair
  EXPECT_EQ(a.hair.file, b.hair.file);
  EXPECT_EQ(a.hair.file_scale, b.hair.file_scale);
  EXPECT_EQ(a.hair.file_rotation_deg, b.hair.file_rotation_deg);
  EXPECT_EQ(a.hair.file_offset, b.hair.file_offset);
  EXPECT_EQ(a.hair.strands, b.hair.strands);
  EXPECT_EQ(a.hair.strips, b.hair.strips);
  EXPECT_EQ(a.hair.clusters_per_strip, b.hair.clusters_per_strip);
  expectSameStyle(a.hair.style, b.hair.style, "hair.style");
  ASSERT_EQ(a.hair.sections.size(), b.hair.sections.size());
  for (std::size_t i = 0; i < a.hair.sections.size(); ++i) {
    EXPECT_EQ(a.hair.sections[i].first_strip, b.hair.sections[i].first_strip);
    EXPECT_EQ(a.hair.sections[i].last_strip, b.hair.sections[i].last_strip);
    expectSameStyle(a.hair.sections[i].style, b.hair.sections[i].style,
                    "hair.sections[" + std::to_string(i) + "]");
  }
  EXPECT_EQ(a.hair.strand_radius, b.hair.strand_radius);
  EXPECT_EQ(a.hair.cluster_radius_top, b.hair.cluster_radius_top);
  EXPECT_EQ(a.hair.cluster_radius_bottom, b.hair.cluster_radius_bottom);
  EXPECT_EQ(a.hair.min_nodes, b.hair.min_nodes);
  EXPECT_EQ(a.hair.max_nodes, b.hair.max_nodes);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(a.hair.color[i], b.hair.color[i]);
  // physics
  EXPECT_EQ(a.physics.gravity, b.physics.gravity);
  EXPECT_EQ(a.physics.hair_linear_density, b.physics.hair_linear_density);
  EXPECT_EQ(a.physics.k_phi, b.physics.k_phi);
  EXPECT_EQ(a.physics.k_theta, b.physics.k_theta);
  EXPECT_EQ(a.physics.k_root, b.physics.k_root);
  EXPECT_EQ(a.physics.bend_damping, b.physics.bend_damping);
  EXPECT_EQ(a.physics.air_drag, b.physics.air_drag);
  EXPECT_EQ(a.physics.friction, b.physics.friction);
  EXPECT_EQ(a.physics.collision_offset, b.physics.collision_offset);
  EXPECT_EQ(a.physics.collision_surface, b.physics.collision_surface);
  EXPECT_EQ(a.physics.field_spacing, b.physics.field_spacing);
  EXPECT_EQ(a.physics.hair_hair, b.physics.hair_hair);
  EXPECT_EQ(a.physics.hair_damping, b.physics.hair_damping);
  EXPECT_EQ(a.physics.hair_max_push, b.physics.hair_max_push);
  EXPECT_EQ(a.physics.hair_tolerance, b.physics.hair_tolerance);
  EXPECT_EQ(a.physics.hair_friction, b.physics.hair_friction);
  EXPECT_EQ(a.physics.hair_stiffness, b.physics.hair_stiffness);
  EXPECT_EQ(a.physics.hair_density_tolerance, b.physics.hair_density_tolerance);
  EXPECT_EQ(a.physics.hair_volume_cell, b.physics.hair_volume_cell);
  EXPECT_EQ(a.physics.substeps, b.physics.substeps);
  EXPECT_EQ(a.physics.fps, b.physics.fps);
  // wind
  EXPECT_EQ(a.wind.direction, b.wind.direction);
  EXPECT_EQ(a.wind.speed, b.wind.speed);
  EXPECT_EQ(a.wind.gust_strength, b.wind.gust_strength);
  EXPECT_EQ(a.wind.gust_frequency, b.wind.gust_frequency);
  EXPECT_EQ(a.wind.gust_scale, b.wind.gust_scale);
  EXPECT_EQ(a.wind.seed, b.wind.seed);
  // motion
  EXPECT_EQ(a.motion.kind, b.motion.kind);
  EXPECT_EQ(a.motion.amplitude_deg, b.motion.amplitude_deg);
  EXPECT_EQ(a.motion.frequency, b.motion.frequency);
  EXPECT_EQ(a.motion.ramp, b.motion.ramp);
  ASSERT_EQ(a.motion.keyframes.size(), b.motion.keyframes.size());
  for (std::size_t i = 0; i < a.motion.keyframes.size(); ++i) {
    EXPECT_EQ(a.motion.keyframes[i].time, b.motion.keyframes[i].time);
    EXPECT_EQ(a.motion.keyframes[i].rotation_deg, b.motion.keyframes[i].rotation_deg);
    EXPECT_EQ(a.motion.keyframes[i].translation, b.motion.keyframes[i].translation);
  }
  // camera
  EXPECT_EQ(a.camera.width, b.camera.width);
  EXPECT_EQ(a.camera.height, b.camera.height);
  EXPECT_EQ(a.camera.up, b.camera.up);
  EXPECT_EQ(a.camera.near, b.camera.near);
  EXPECT_EQ(a.camera.far, b.camera.far);
  EXPECT_EQ(a.camera.position, b.camera.position);
  EXPECT_EQ(a.camera.target, b.camera.target);
  EXPECT_EQ(a.camera.fov_deg, b.camera.fov_deg);
  ASSERT_EQ(a.camera.keyframes.size(), b.camera.keyframes.size());
  for (std::size_t i = 0; i < a.camera.keyframes.size(); ++i) {
    EXPECT_EQ(a.camera.keyframes[i].time, b.camera.keyframes[i].time);
    EXPECT_EQ(a.camera.keyframes[i].position, b.camera.keyframes[i].position);
    EXPECT_EQ(a.camera.keyframes[i].target, b.camera.keyframes[i].target);
    EXPECT_EQ(a.camera.keyframes[i].fov_deg, b.camera.keyframes[i].fov_deg);
  }
  // lod
  EXPECT_EQ(a.lod.strip_max_px, b.lod.strip_max_px);
  EXPECT_EQ(a.lod.cluster_max_px, b.lod.cluster_max_px);
  EXPECT_EQ(a.lod.height_weight, b.lod.height_weight);
  EXPECT_EQ(a.lod.strip_max_force, b.lod.strip_max_force);
  EXPECT_EQ(a.lod.cluster_max_force, b.lod.cluster_max_force);
  EXPECT_EQ(a.lod.hysteresis, b.lod.hysteresis);
  EXPECT_EQ(a.lod.min_frames, b.lod.min_frames);
  EXPECT_EQ(a.lod.fade_frames, b.lod.fade_frames);
  EXPECT_EQ(a.lod.occluder_scale, b.lod.occluder_scale);
  EXPECT_EQ(a.lod.frustum_margin, b.lod.frustum_margin);
  EXPECT_EQ(a.lod.ring_points, b.lod.ring_points);
  EXPECT_EQ(a.lod.max_depth, b.lod.max_depth);
  EXPECT_EQ(a.lod.pixels_per_edge, b.lod.pixels_per_edge);
  EXPECT_EQ(a.lod.hybrid, b.lod.hybrid);
  EXPECT_EQ(a.lod.hybrid_spread, b.lod.hybrid_spread);
  // simulation
  EXPECT_EQ(a.simulation.frames, b.simulation.frames);
  EXPECT_EQ(a.simulation.lod, b.simulation.lod);
  // render
  EXPECT_EQ(a.render.background_top, b.render.background_top);
  EXPECT_EQ(a.render.background_bottom, b.render.background_bottom);
  EXPECT_EQ(a.render.tip_color.has_value(), b.render.tip_color.has_value());
  if (a.render.tip_color && b.render.tip_color) {
    EXPECT_EQ(*a.render.tip_color, *b.render.tip_color);
  }
  EXPECT_EQ(a.render.color_variation, b.render.color_variation);
  EXPECT_EQ(a.render.head_color, b.render.head_color);
  EXPECT_EQ(a.render.light_direction, b.render.light_direction);
  EXPECT_EQ(a.render.light_color, b.render.light_color);
  EXPECT_EQ(a.render.light_intensity, b.render.light_intensity);
  EXPECT_EQ(a.render.fill_direction, b.render.fill_direction);
  EXPECT_EQ(a.render.fill_intensity, b.render.fill_intensity);
  EXPECT_EQ(a.render.ambient, b.render.ambient);
  EXPECT_EQ(a.render.specular, b.render.specular);
  EXPECT_EQ(a.render.specular_secondary, b.render.specular_secondary);
  EXPECT_EQ(a.render.shininess, b.render.shininess);
  EXPECT_EQ(a.render.shininess_secondary, b.render.shininess_secondary);
  EXPECT_EQ(a.render.highlight_shift, b.render.highlight_shift);
  EXPECT_EQ(a.render.strand_width_px, b.render.strand_width_px);
  EXPECT_EQ(a.render.strand_raster, b.render.strand_raster);
  EXPECT_EQ(a.render.surface_strand_density, b.render.surface_strand_density);
  EXPECT_EQ(a.render.shadows, b.render.shadows);
  EXPECT_EQ(a.render.shadow_layers, b.render.shadow_layers);
  EXPECT_EQ(a.render.shadow_map_size, b.render.shadow_map_size);
  EXPECT_EQ(a.render.strand_opacity, b.render.strand_opacity);
  EXPECT_EQ(a.render.msaa, b.render.msaa);
  EXPECT_EQ(a.render.motion_blur_subframes, b.render.motion_blur_subframes);
  EXPECT_EQ(a.render.shutter, b.render.shutter);
  EXPECT_EQ(a.render.overlay, b.render.overlay);
}

/// Parses `text` as "bad.json", expects an InputError "bad.json: <path>: ..." whose message
/// contains `word`, and returns the message.
std::string expectError(const std::string& text, const std::string& path, const std::string& word) {
  try {
    parseScene(text, "bad.json");
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("bad.json: " + path + ": ", 0), 0u) << m;
    EXPECT_NE(m.find(word), std::string::npos) << m;
    return m;
  }
  ADD_FAILURE() << "no error for " << text;
  return {};
}

std::string sourceFile(const std::string& rel) {
  return std::string(HAIRLOD_SOURCE_DIR) + "/" + rel;
}

fs::path tmpDir(const std::string& name) {
  const fs::path d = fs::path(HAIRLOD_TEST_TMP) / "scene_json" / name;
  fs::create_directories(d);
  return d;
}

void writeText(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}

/// A scene with every field different from its default.
SceneDesc nonDefaultScene() {
  SceneDesc s;
  s.name = "everything";
  s.seed = 4000000000u;
  s.head.mesh = "/abs/head.obj";
  s.head.scale = 0.01f;
  s.head.offset = Vec3(0.1f, -0.2f, 0.3f);
  s.head.has_ellipsoid = true;
  s.head.ellipsoid_center = Vec3(0.0f, 0.05f, -0.01f);
  s.head.ellipsoid_radii = Vec3(0.09f, 0.115f, 0.1f);
  s.head.hairline_front_deg = 10.5f;
  s.head.hairline_side_deg = 90.0f;
  s.head.hairline_back_deg = 130.0f;
  s.head.part_elevation_deg = -12.25f;
  s.body.mesh = "/abs/body.obj";
  s.body.scale = 0.02f;
  s.body.offset = Vec3(0.0f, -0.05f, 0.01f);
  s.hair.file = "/abs/rest.hair";
  s.hair.file_scale = 0.01f;
  s.hair.file_rotation_deg = Vec3(-90, 0, 12.5f);
  s.hair.file_offset = Vec3(0, -0.02f, 0.01f);
  s.hair.strands = 1000;
  s.hair.strips = 50;
  s.hair.clusters_per_strip = 4;
  s.hair.style.kind = StyleKind::Curly;
  s.hair.style.length = 0.123456789f;
  s.hair.style.length_variation = 0.2f;
  s.hair.style.angle_deg = 33.3f;
  s.hair.style.period = 0.041f;
  s.hair.style.variation = -0.5f;
  s.hair.style.lift_deg = -10.0f;
  s.hair.style.droop = 2.5f;
  s.hair.style.layer_gap = 0.003f;
  s.hair.style.jitter_deg = 7.0f;
  s.hair.style.smoothness = 0.01f;
  SectionStyle sec;
  sec.first_strip = 10;
  sec.last_strip = 20;
  sec.style = s.hair.style;
  sec.style.kind = StyleKind::Straight;
  sec.style.length = 0.1f;
  s.hair.sections.push_back(sec);
  sec.first_strip = 30;
  sec.last_strip = 30;
  sec.style.kind = StyleKind::Wavy;
  s.hair.sections.push_back(sec);
  s.hair.strand_radius = 3.3e-5f;
  s.hair.cluster_radius_top = 0.003f;
  s.hair.cluster_radius_bottom = 0.009f;
  s.hair.min_nodes = 5;
  s.hair.max_nodes = 50;
  s.hair.color[0] = 0.9f;
  s.hair.color[1] = 0.8f;
  s.hair.color[2] = 0.1f;
  s.physics.gravity = Vec3(0.5f, -9.0f, 0.25f);
  s.physics.hair_linear_density = 3.0e-3f;
  s.physics.k_phi = 2.0e-4f;
  s.physics.k_theta = 3.0e-4f;
  s.physics.k_root = 5.0e-4f;
  s.physics.bend_damping = 1.0e-6f;
  s.physics.air_drag = 3.0e-4f;
  s.physics.friction = 0.7f;
  s.physics.collision_offset = 0.003f;
  s.physics.collision_surface = PhysicsDesc::CollisionSurface::Mesh;
  s.physics.field_spacing = 0.004f;
  s.physics.hair_hair = PhysicsDesc::HairHair::Pairs;
  s.physics.hair_damping = 0.75f;
  s.physics.hair_max_push = 0.003f;
  s.physics.hair_tolerance = 0.001f;
  s.physics.hair_friction = 0.25f;
  s.physics.hair_stiffness = 0.2f;
  s.physics.hair_density_tolerance = 1.5f;
  s.physics.hair_volume_cell = 0.015f;
  s.physics.substeps = 8;
  s.physics.fps = 60.0f;
  s.wind.direction = Vec3(0.6f, 0.0f, -0.8f);
  s.wind.speed = 2.5f;
  s.wind.gust_strength = 1.25f;
  s.wind.gust_frequency = 0.3f;
  s.wind.gust_scale = 1.5f;
  s.wind.seed = 99;
  s.motion.kind = MotionKind::Keyframes;
  s.motion.amplitude_deg = 30.0f;
  s.motion.frequency = 1.5f;
  s.motion.ramp = 0.25f;
  s.motion.keyframes.push_back({0.0f, Vec3(0, 0, 0), Vec3(0, 0, 0)});
  s.motion.keyframes.push_back({0.5f, Vec3(10, -20, 30), Vec3(0.01f, 0.02f, 0.03f)});
  s.motion.keyframes.push_back({1.25f, Vec3(-5, 0, 0), Vec3(0, 0, -0.1f)});
  s.camera.width = 1920;
  s.camera.height = 1080;
  s.camera.up = Vec3(0.0f, 0.0f, 1.0f);
  s.camera.near = 0.05f;
  s.camera.far = 250.0f;
  s.camera.position = Vec3(1.0f, 0.2f, 0.3f);
  s.camera.target = Vec3(0.0f, 0.05f, -0.01f);
  s.camera.fov_deg = 35.5f;
  s.camera.keyframes = {{0.25f, Vec3(0.1f, 0.2f, 0.3f), Vec3(0, 0, 0), 30.0f},
                        {1.5f, Vec3(-1, 0.5f, 2), Vec3(0, -0.1f, 0), 55.25f}};
  s.lod.strip_max_px = 70.0f;
  s.lod.cluster_max_px = 300.5f;
  s.lod.height_weight = 1.2f;
  s.lod.strip_max_force = 2.0e-3f;
  s.lod.cluster_max_force = 5.0e-3f;
  s.lod.hysteresis = 0.3f;
  s.lod.min_frames = 20;
  s.lod.fade_frames = 12;
  s.lod.occluder_scale = 0.75f;
  s.lod.frustum_margin = 0.05f;
  s.lod.ring_points = 6;
  s.lod.max_depth = 2;
  s.lod.pixels_per_edge = 3.5f;
  s.lod.hybrid = 8;
  s.lod.hybrid_spread = 0.002f;
  s.simulation.frames = 123;
  s.simulation.lod = "clusters";
  s.render.background_top = Vec3(0.5f, 0.25f, 0.125f);
  s.render.tip_color = Vec3(0.9f, 0.8f, 0.7f);
  s.render.light_direction = Vec3(1, 2, 3);
  s.render.shadows = false;
  s.render.shadow_layers = 24;
  s.render.msaa = 2;
  s.render.motion_blur_subframes = 5;
  s.render.overlay = true;
  s.render.strand_width_px = 1.5f;
  s.render.strand_raster = RenderDesc::StrandRaster::Cpu;
  return s;
}

// ---------------------------------------------------------------------------------------
// parsing

TEST(SceneJson, EmptyObjectGivesDefaults) {
  const SceneDesc s = parseScene("{}", "empty.json");
  expectSameScene(s, SceneDesc{});
  EXPECT_EQ(s.source, "");
  EXPECT_EQ(sceneToJson(s), sceneToJson(SceneDesc{}));
}

TEST(SceneJson, EmptySectionObjectsGiveDefaults) {
  const SceneDesc s = parseScene(
      R"({"head": {}, "hair": {"style": {}, "sections": []}, "physics": {}, "wind": {},
          "motion": {"keyframes": []}, "camera": {}, "lod": {}, "simulation": {}})",
      "empty.json");
  expectSameScene(s, SceneDesc{});
}

TEST(SceneJson, TheCollisionSurfaceIsTheFieldsUnlessTheMeshIsAskedFor) {
  // the fields by default; "auto" (the default before the fields held strips as well as the
  // meshes) reads as the fields and is written as them
  EXPECT_EQ(SceneDesc{}.physics.collision_surface, PhysicsDesc::CollisionSurface::Field);
  for (const char* name : {"field", "auto"}) {
    const SceneDesc s = parseScene(
        std::string(R"({"physics": {"collision_surface": ")") + name + "\"}}", "surface.json");
    EXPECT_EQ(s.physics.collision_surface, PhysicsDesc::CollisionSurface::Field) << name;
    EXPECT_EQ(sceneToJson(s), sceneToJson(SceneDesc{})) << name;
  }
  const SceneDesc mesh = parseScene(R"({"physics": {"collision_surface": "mesh"}})", "m.json");
  EXPECT_EQ(mesh.physics.collision_surface, PhysicsDesc::CollisionSurface::Mesh);
}

TEST(SceneJson, TheTipColourFollowsTheHairColourUnlessGiven) {
  // a scene that sets only hair.color draws its tips in that colour, lighter; one that sets
  // render.tip_color keeps it; writing keeps which it was
  const SceneDesc red = parseScene(R"({"hair": {"color": [0.5, 0.1, 0.05]}})", "red.json");
  EXPECT_FALSE(red.render.tip_color.has_value());
  EXPECT_TRUE(tipColor(red).isApprox(Vec3(0.6f, 0.12f, 0.06f)));
  EXPECT_EQ(sceneToJson(red).find("tip_color"), std::string::npos);
  const SceneDesc given = parseScene(
      R"({"hair": {"color": [0.5, 0.1, 0.05]}, "render": {"tip_color": [0.2, 0.3, 0.4]}})",
      "given.json");
  EXPECT_TRUE(tipColor(given).isApprox(Vec3(0.2f, 0.3f, 0.4f)));
  EXPECT_TRUE(tipColor(parseScene(sceneToJson(given), "again.json")).isApprox(tipColor(given)));
}

TEST(SceneJson, ParsesTopLevel) {
  const SceneDesc s = parseScene(R"({"name": "mine", "seed": 4294967295})", "a.json");
  EXPECT_EQ(s.name, "mine");
  EXPECT_EQ(s.seed, 4294967295u);
}

TEST(SceneJson, ParsesHead) {
  const SceneDesc s = parseScene(R"({"head": {"mesh": "h.obj", "scale": 0.01, "offset": [1, 2, 3],
      "ellipsoid_center": [0, 0.1, 0], "ellipsoid_radii": [0.1, 0.12, 0.11],
      "hairline_front_deg": 5, "hairline_side_deg": 100, "hairline_back_deg": 120,
      "part_elevation_deg": -20}})",
                                 "a.json");
  EXPECT_EQ(s.head.mesh, "h.obj");  // parseScene leaves paths as written
  EXPECT_EQ(s.head.scale, 0.01f);
  EXPECT_EQ(s.head.offset, Vec3(1, 2, 3));
  EXPECT_TRUE(s.head.has_ellipsoid);  // implied by the ellipsoid fields
  EXPECT_EQ(s.head.ellipsoid_center, Vec3(0, 0.1f, 0));
  EXPECT_EQ(s.head.ellipsoid_radii, Vec3(0.1f, 0.12f, 0.11f));
  EXPECT_EQ(s.head.hairline_front_deg, 5.0f);
  EXPECT_EQ(s.head.hairline_side_deg, 100.0f);
  EXPECT_EQ(s.head.hairline_back_deg, 120.0f);
  EXPECT_EQ(s.head.part_elevation_deg, -20.0f);
}

TEST(SceneJson, ParsesBody) {
  const SceneDesc s = parseScene(
      R"({"body": {"mesh": "torso.obj", "scale": 0.01, "offset": [0, -0.3, 0.02]}})", "a.json");
  EXPECT_EQ(s.body.mesh, "torso.obj");  // parseScene leaves paths as written
  EXPECT_EQ(s.body.scale, 0.01f);
  EXPECT_EQ(s.body.offset, Vec3(0, -0.3f, 0.02f));
  // the default: no body; the built-in body by name
  EXPECT_EQ(parseScene("{}", "a.json").body.mesh, "");
  const SceneDesc b = parseScene(R"({"body": {"mesh": "shoulders"}})", "a.json");
  EXPECT_EQ(b.body.mesh, "shoulders");
  EXPECT_EQ(b.body.scale, 1.0f);
  EXPECT_EQ(b.body.offset, Vec3(0, 0, 0));
  // written after the head, and read back
  const std::string text = sceneToJson(s);
  EXPECT_NE(text.find("\n  \"body\": {\n    \"mesh\": \"torso.obj\",\n    \"scale\": 0.01,\n"
                      "    \"offset\": [0.0, -0.3, 0.02]\n  },\n  \"hair\""),
            std::string::npos)
      << text;
  expectSameScene(parseScene(text, "b.json"), s);
}

TEST(SceneJson, EllipsoidFlagFalseKeepsValuesWithoutRequiringRadii) {
  const SceneDesc s =
      parseScene(R"({"head": {"has_ellipsoid": false, "ellipsoid_center": [0, 1, 0]}})", "a.json");
  EXPECT_FALSE(s.head.has_ellipsoid);
  EXPECT_EQ(s.head.ellipsoid_center, Vec3(0, 1, 0));
}

TEST(SceneJson, ParsesHair) {
  const SceneDesc s = parseScene(R"({"hair": {"file": "x.hair", "file_scale": 0.01,
      "file_rotation_deg": [-90, 0, 0], "file_offset": [0, 0.1, 0], "strands": 2000, "strips": 100,
      "clusters_per_strip": 2, "strand_radius": 5e-5, "cluster_radius_top": 0.002,
      "cluster_radius_bottom": 0.01, "min_nodes": 4, "max_nodes": 32,
      "color": [0.1, 0.2, 0.3]}})",
                                 "a.json");
  EXPECT_EQ(s.hair.file, "x.hair");
  EXPECT_EQ(s.hair.file_scale, 0.01f);
  EXPECT_EQ(s.hair.file_rotation_deg, Vec3(-90, 0, 0));
  EXPECT_EQ(s.hair.file_offset, Vec3(0, 0.1f, 0));
  EXPECT_EQ(s.hair.strands, 2000);
  EXPECT_EQ(s.hair.strips, 100);
  EXPECT_EQ(s.hair.clusters_per_strip, 2);
  EXPECT_EQ(s.hair.strand_radius, 5e-5f);
  EXPECT_EQ(s.hair.cluster_radius_top, 0.002f);
  EXPECT_EQ(s.hair.cluster_radius_bottom, 0.01f);
  EXPECT_EQ(s.hair.min_nodes, 4);
  EXPECT_EQ(s.hair.max_nodes, 32);
  EXPECT_EQ(s.hair.color[0], 0.1f);
  EXPECT_EQ(s.hair.color[1], 0.2f);
  EXPECT_EQ(s.hair.color[2], 0.3f);
}

TEST(SceneJson, ParsesStyle) {
  const SceneDesc s = parseScene(R"({"hair": {"style": {"kind": "straight", "length": 0.2,
      "length_variation": 0.1, "angle_deg": 10, "period": 0.02, "variation": 0.5,
      "lift_deg": 30, "droop": 2, "layer_gap": 0.004, "jitter_deg": 1, "smoothness": 0.01}}})",
                                 "a.json");
  const StyleDesc& st = s.hair.style;
  EXPECT_EQ(st.kind, StyleKind::Straight);
  EXPECT_EQ(st.length, 0.2f);
  EXPECT_EQ(st.length_variation, 0.1f);
  EXPECT_EQ(st.angle_deg, 10.0f);
  EXPECT_EQ(st.period, 0.02f);
  EXPECT_EQ(st.variation, 0.5f);
  EXPECT_EQ(st.lift_deg, 30.0f);
  EXPECT_EQ(st.droop, 2.0f);
  EXPECT_EQ(st.layer_gap, 0.004f);
  EXPECT_EQ(st.jitter_deg, 1.0f);
  EXPECT_EQ(st.smoothness, 0.01f);
}

TEST(SceneJson, ParsesPhysics) {
  const SceneDesc s =
      parseScene(R"({"physics": {"gravity": [0, -1.62, 0], "hair_linear_density": 1e-4,
      "k_phi": 1e-3, "k_theta": 2e-3, "k_root": 3e-3, "bend_damping": 1e-6, "air_drag": 1e-3,
      "friction": 0.5, "collision_offset": 0.001, "substeps": 10, "fps": 24}})",
                 "a.json");
  const PhysicsDesc& p = s.physics;
  EXPECT_EQ(p.gravity, Vec3(0, -1.62f, 0));
  EXPECT_EQ(p.hair_linear_density, 1e-4f);
  EXPECT_EQ(p.k_phi, 1e-3f);
  EXPECT_EQ(p.k_theta, 2e-3f);
  EXPECT_EQ(p.k_root, 3e-3f);
  EXPECT_EQ(p.bend_damping, 1e-6f);
  EXPECT_EQ(p.air_drag, 1e-3f);
  EXPECT_EQ(p.friction, 0.5f);
  EXPECT_EQ(p.collision_offset, 0.001f);
  EXPECT_EQ(p.substeps, 10);
  EXPECT_EQ(p.fps, 24.0f);
}

TEST(SceneJson, ParsesWindAndNormalisesDirection) {
  const SceneDesc s = parseScene(R"({"wind": {"direction": [3, 0, -4], "speed": 2,
      "gust_strength": 0.5, "gust_frequency": 2, "gust_scale": 0.3, "seed": 11}})",
                                 "a.json");
  EXPECT_NEAR(s.wind.direction.x(), 0.6f, 1e-7f);
  EXPECT_EQ(s.wind.direction.y(), 0.0f);
  EXPECT_NEAR(s.wind.direction.z(), -0.8f, 1e-7f);
  EXPECT_NEAR(s.wind.direction.norm(), 1.0f, 1e-6f);
  EXPECT_EQ(s.wind.speed, 2.0f);
  EXPECT_EQ(s.wind.gust_strength, 0.5f);
  EXPECT_EQ(s.wind.gust_frequency, 2.0f);
  EXPECT_EQ(s.wind.gust_scale, 0.3f);
  EXPECT_EQ(s.wind.seed, 11u);
}

TEST(SceneJson, ParsesMotionWithKeyframes) {
  const SceneDesc s = parseScene(R"({"motion": {"kind": "keyframes", "amplitude_deg": 5,
      "frequency": 2, "ramp": 1, "keyframes": [
        {"time": 0},
        {"time": 0.5, "rotation_deg": [10, 0, 0], "translation": [0, 0.01, 0]}]}})",
                                 "a.json");
  EXPECT_EQ(s.motion.kind, MotionKind::Keyframes);
  EXPECT_EQ(s.motion.amplitude_deg, 5.0f);
  EXPECT_EQ(s.motion.frequency, 2.0f);
  EXPECT_EQ(s.motion.ramp, 1.0f);
  ASSERT_EQ(s.motion.keyframes.size(), 2u);
  EXPECT_EQ(s.motion.keyframes[0].time, 0.0f);
  EXPECT_EQ(s.motion.keyframes[0].rotation_deg, Vec3::Zero());
  EXPECT_EQ(s.motion.keyframes[1].time, 0.5f);
  EXPECT_EQ(s.motion.keyframes[1].rotation_deg, Vec3(10, 0, 0));
  EXPECT_EQ(s.motion.keyframes[1].translation, Vec3(0, 0.01f, 0));
  EXPECT_EQ(parseScene(R"({"motion": {"kind": "shake"}})", "a.json").motion.kind,
            MotionKind::Shake);
}

TEST(SceneJson, ParsesSimulation) {
  const SceneDesc s = parseScene(R"({"simulation": {"frames": 1000000, "lod": "clusters"}})", "a");
  EXPECT_EQ(s.simulation.frames, 1000000);
  EXPECT_EQ(s.simulation.lod, "clusters");
}

TEST(SceneJson, DefaultsOfCameraLodAndSimulation) {
  const SceneDesc s = parseScene("{}", "a.json");
  EXPECT_EQ(s.simulation.lod, "auto");
  EXPECT_EQ(s.camera.width, 1280);
  EXPECT_EQ(s.camera.height, 720);
  EXPECT_EQ(s.camera.fov_deg, 40.0f);
  EXPECT_EQ(s.lod.strip_max_px, 90.0f);
  EXPECT_EQ(s.lod.ring_points, 4);
  EXPECT_EQ(s.lod.hybrid, 1);
  // the default path: zooms out from 0.5 m to 10 m from the target over 8 s
  const std::vector<CameraKeyDesc> path = CameraDesc::defaultCameraPath();
  ASSERT_EQ(s.camera.keyframes.size(), path.size());
  ASSERT_EQ(path.size(), 4u);
  EXPECT_EQ(path.front().time, 0.0f);
  EXPECT_EQ(path.back().time, 8.0f);
  EXPECT_NEAR((path.front().position - path.front().target).norm(), 0.5f,
              1e-3f);  // positions rounded to the mm
  EXPECT_NEAR((path.back().position - path.back().target).norm(), 10.0f, 1e-3f);
  for (std::size_t i = 0; i < path.size(); ++i) {
    EXPECT_EQ(s.camera.keyframes[i].time, path[i].time);
    EXPECT_EQ(s.camera.keyframes[i].position, path[i].position);
    EXPECT_EQ(s.camera.keyframes[i].target, path[i].target);
    EXPECT_EQ(s.camera.keyframes[i].fov_deg, path[i].fov_deg);
  }
  // a camera object without keyframes keeps the default path
  EXPECT_EQ(parseScene(R"({"camera": {"fov_deg": 50}})", "a.json").camera.keyframes.size(),
            path.size());
}

TEST(SceneJson, ParsesCamera) {
  const SceneDesc s = parseScene(R"({"camera": {"width": 640, "height": 480,
      "up": [0, 0, 1], "near": 0.1, "far": 50, "position": [1, 2, 3], "target": [0, 0.5, 0],
      "fov_deg": 60, "keyframes": [
        {"time": 0, "position": [0, 0, 2], "target": [0, 0, 0], "fov_deg": 30},
        {"time": 1.5, "position": [0, 1, 4]},
        {"time": 3, "target": [0.1, 0, 0]}]}})",
                                 "a.json");
  const CameraDesc& c = s.camera;
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_EQ(c.up, Vec3(0, 0, 1));
  EXPECT_EQ(c.near, 0.1f);
  EXPECT_EQ(c.far, 50.0f);
  EXPECT_EQ(c.position, Vec3(1, 2, 3));
  EXPECT_EQ(c.target, Vec3(0, 0.5f, 0));
  EXPECT_EQ(c.fov_deg, 60.0f);
  ASSERT_EQ(c.keyframes.size(), 3u);  // replaces the default path entirely
  EXPECT_EQ(c.keyframes[0].time, 0.0f);
  EXPECT_EQ(c.keyframes[0].position, Vec3(0, 0, 2));
  EXPECT_EQ(c.keyframes[0].target, Vec3::Zero());
  EXPECT_EQ(c.keyframes[0].fov_deg, 30.0f);
  EXPECT_EQ(c.keyframes[1].time, 1.5f);
  EXPECT_EQ(c.keyframes[1].position, Vec3(0, 1, 4));
  EXPECT_EQ(c.keyframes[1].target, CameraKeyDesc{}.target);    // a key's default
  EXPECT_EQ(c.keyframes[1].fov_deg, CameraKeyDesc{}.fov_deg);  // a key's default
  EXPECT_EQ(c.keyframes[2].position, CameraKeyDesc{}.position);
  EXPECT_EQ(c.keyframes[2].target, Vec3(0.1f, 0, 0));
}

TEST(SceneJson, EmptyCameraKeyframesGiveAFixedCamera) {
  const SceneDesc s = parseScene(
      R"({"camera": {"position": [0, 0, -1], "target": [0, 0, 0], "keyframes": []}})", "a.json");
  EXPECT_TRUE(s.camera.keyframes.empty());
  EXPECT_EQ(s.camera.position, Vec3(0, 0, -1));
  // and it is written back as an empty array, so it stays fixed
  const SceneDesc back = parseScene(sceneToJson(s), "b.json");
  EXPECT_TRUE(back.camera.keyframes.empty());
  EXPECT_NE(sceneToJson(s).find("\"keyframes\": []\n  },\n  \"lod\""), std::string::npos)
      << sceneToJson(s);
}

TEST(SceneJson, ParsesLod) {
  const SceneDesc s = parseScene(R"({"lod": {"strip_max_px": 50, "cluster_max_px": 150.5,
      "height_weight": 1.9, "strip_max_force": 0, "cluster_max_force": 0, "hysteresis": 0.9,
      "min_frames": 0, "fade_frames": 1000, "occluder_scale": 0, "frustum_margin": 10,
      "ring_points": 16, "max_depth": 0, "pixels_per_edge": 1000, "hybrid": 64,
      "hybrid_spread": 0.05}})",
                                 "a.json");
  const LodDesc& l = s.lod;
  EXPECT_EQ(l.strip_max_px, 50.0f);
  EXPECT_EQ(l.cluster_max_px, 150.5f);
  EXPECT_EQ(l.height_weight, 1.9f);
  EXPECT_EQ(l.strip_max_force, 0.0f);
  EXPECT_EQ(l.cluster_max_force, 0.0f);  // equal forces are allowed
  EXPECT_EQ(l.hysteresis, 0.9f);
  EXPECT_EQ(l.min_frames, 0);
  EXPECT_EQ(l.fade_frames, 1000);
  EXPECT_EQ(l.occluder_scale, 0.0f);
  EXPECT_EQ(l.frustum_margin, 10.0f);
  EXPECT_EQ(l.ring_points, 16);
  EXPECT_EQ(l.max_depth, 0);
  EXPECT_EQ(l.pixels_per_edge, 1000.0f);
  EXPECT_EQ(l.hybrid, 64);
  EXPECT_EQ(l.hybrid_spread, 0.05f);
}

TEST(SceneJson, IntegralFloatAcceptedForIntegerField) {
  EXPECT_EQ(parseScene(R"({"hair": {"strands": 2e3, "strips": 10.0}})", "a").hair.strands, 2000);
}

TEST(SceneJson, SectionStyleInheritsAndOverrides) {
  const SceneDesc s = parseScene(R"({"hair": {
      "style": {"kind": "curly", "length": 0.4, "period": 0.03},
      "sections": [{"first_strip": 5, "last_strip": 9, "style": {"length": 0.1}},
                   {"first_strip": 10, "last_strip": 10}]}})",
                                 "a.json");
  ASSERT_EQ(s.hair.sections.size(), 2u);
  const SectionStyle& a = s.hair.sections[0];
  EXPECT_EQ(a.first_strip, 5);
  EXPECT_EQ(a.last_strip, 9);
  EXPECT_EQ(a.style.length, 0.1f);                      // overridden
  EXPECT_EQ(a.style.kind, StyleKind::Curly);            // from hair.style
  EXPECT_EQ(a.style.period, 0.03f);                     // from hair.style
  EXPECT_EQ(a.style.angle_deg, StyleDesc{}.angle_deg);  // hair.style's default
  expectSameStyle(s.hair.sections[1].style, s.hair.style, "no overrides");
}

// ---------------------------------------------------------------------------------------
// writing

TEST(SceneJson, RoundTripOfNonDefaultScene) {
  const SceneDesc s = nonDefaultScene();
  const std::string text = sceneToJson(s);
  const SceneDesc back = parseScene(text, "roundtrip.json");
  expectSameScene(back, s);
  EXPECT_EQ(sceneToJson(back), text);
}

TEST(SceneJson, RoundTripOfDefaultScene) {
  expectSameScene(parseScene(sceneToJson(SceneDesc{}), "d.json"), SceneDesc{});
}

TEST(SceneJson, RoundTripKeepsNormalisedWindDirection) {
  const SceneDesc s = parseScene(R"({"wind": {"direction": [0.4, 0.1, -1]}})", "a.json");
  const SceneDesc back = parseScene(sceneToJson(s), "b.json");
  EXPECT_EQ(back.wind.direction, s.wind.direction);
}

TEST(SceneJson, WriterIsPrettyAndOmitsSource) {
  SceneDesc s;
  s.source = "/somewhere/scene.json";
  const std::string text = sceneToJson(s);
  EXPECT_EQ(text.find("source"), std::string::npos);
  EXPECT_NE(text.find("\n  \"hair\": {\n    \"file\""), std::string::npos) << text;
  EXPECT_NE(text.find("\"length\": 0.38,"), std::string::npos) << "shortest float form";
  EXPECT_NE(text.find("\"gravity\": [0.0, -9.81, 0.0],"), std::string::npos) << "vectors inline";
  EXPECT_NE(text.find("\"sections\": [],"), std::string::npos);
  // the new blocks in scene.h order, between motion and simulation
  const auto motion = text.find("\n  \"motion\": {"), camera = text.find("\n  \"camera\": {"),
             lod = text.find("\n  \"lod\": {"), simulation = text.find("\n  \"simulation\": {");
  ASSERT_NE(camera, std::string::npos) << text;
  ASSERT_NE(lod, std::string::npos) << text;
  EXPECT_LT(motion, camera);
  EXPECT_LT(camera, lod);
  EXPECT_LT(lod, simulation);
  EXPECT_NE(text.find("\"width\": 1280,"), std::string::npos) << "integers as integers";
  EXPECT_NE(text.find("\"up\": [0.0, 1.0, 0.0],"), std::string::npos) << text;
  EXPECT_NE(text.find("\"lod\": \"auto\""), std::string::npos) << text;
}

// ---------------------------------------------------------------------------------------
// errors: each names the file, the field path and what was expected

TEST(SceneJsonErrors, SyntaxErrorNamesByteOffset) {
  const std::string m = expectError("{\"seed\": 1,\n \"hair\": {]}", "byte 23", "invalid JSON");
  EXPECT_NE(m.find("line 2"), std::string::npos) << m;
  expectError("", "byte 1", "invalid JSON");
}

TEST(SceneJson, ParsesRender) {
  const SceneDesc s = parseScene(R"({"render": {"background_top": [1, 0.5, 0], "shadows": false,
      "shadow_layers": 8, "msaa": 1, "motion_blur_subframes": 4, "overlay": true,
      "strand_width_px": 2, "light_direction": [0, 1, 0]}})",
                                 "a.json");
  EXPECT_EQ(s.render.background_top, Vec3(1, 0.5f, 0));
  EXPECT_FALSE(s.render.shadows);
  EXPECT_EQ(s.render.shadow_layers, 8);
  EXPECT_EQ(s.render.msaa, 1);
  EXPECT_EQ(s.render.motion_blur_subframes, 4);
  EXPECT_TRUE(s.render.overlay);
  EXPECT_EQ(s.render.strand_width_px, 2.0f);
  EXPECT_EQ(s.render.light_direction, Vec3(0, 1, 0));
}

TEST(SceneJsonErrors, RenderFields) {
  expectError(R"({"render": {"shadow_layers": 4}})", "render.shadow_layers", "[8, 32]");
  expectError(R"({"render": {"msaa": 3}})", "render.msaa", "1, 2 or 4");
  expectError(R"({"render": {"shadows": 1}})", "render.shadows", "expected");
  expectError(R"({"render": {"light_direction": [0, 0, 0]}})", "render.light_direction", "nonzero");
  expectError(R"({"render": {"background_top": [2, 0, 0]}})", "render.background_top[0]", "[0, 1]");
  expectError(R"({"render": {"msa": 4}})", "render.msa", "unknown field");
  expectError(R"({"render": {"strand_raster": "gpu"}})", "render.strand_raster", "cpu");
}

TEST(SceneJsonErrors, TopLevelNotObject) {
  expectError("[1, 2]", "top level", "expected an object");
}

TEST(SceneJsonErrors, UnknownFieldAtTopLevel) {
  const std::string m = expectError(R"({"hiar": {}})", "hiar", "unknown field");
  EXPECT_NE(m.find("name, seed, head, body, hair, physics, wind, motion, camera, lod, simulation"),
            std::string::npos)
      << m;
}

TEST(SceneJsonErrors, UnknownFieldAtDepth1) {
  const std::string m = expectError(R"({"hair": {"strnds": 10}})", "hair.strnds", "unknown field");
  EXPECT_NE(
      m.find(
          "expected one of: file, file_scale, file_rotation_deg, file_offset, file_nodes, strands"),
      std::string::npos)
      << m;
}

TEST(SceneJsonErrors, UnknownFieldAtDepth3) {
  expectError(R"({"hair": {"style": {"lenght": 0.1}}})", "hair.style.lenght",
              "unknown field; expected one of: kind, length, length_variation");
  expectError(R"({"hair": {"sections": [{}, {"style": {"knd": "wavy"}}]}})",
              "hair.sections[1].style.knd", "expected one of: kind, length");
}

TEST(SceneJsonErrors, BodyFieldsAreChecked) {
  const std::string m = expectError(R"({"body": {"mesh": "shoulders", "radius": 0.2}})",
                                    "body.radius", "unknown field");
  EXPECT_NE(m.find("expected one of: mesh, scale, offset"), std::string::npos) << m;
  expectError(R"({"body": "shoulders"})", "body", "expected an object, got \"shoulders\"");
  expectError(R"({"body": {"mesh": 1}})", "body.mesh", "expected a string, got 1");
  expectError(R"({"body": {"scale": 0}})", "body.scale", "expected a number in [0.0001, 10000]");
  expectError(R"({"body": {"offset": [0, -1000, 0]}})", "body.offset[1]",
              "expected a number in [-100, 100] m, got -1000");
}

TEST(SceneJsonErrors, WrongTypes) {
  expectError(R"({"hair": {"style": {"length": "long"}}})", "hair.style.length",
              "expected a number in [0.005, 3] m, got \"long\"");
  expectError(R"({"name": 5})", "name", "expected a string, got 5");
  expectError(R"({"hair": 5})", "hair", "expected an object, got 5");
  expectError(R"({"physics": {"gravity": [0, -9.8]}})", "physics.gravity",
              "expected an array of 3 numbers");
  expectError(R"({"physics": {"gravity": [0, "down", 0]}})", "physics.gravity",
              "expected an array of 3 numbers");
  expectError(R"({"head": {"has_ellipsoid": 1}})", "head.has_ellipsoid", "expected true or false");
  expectError(R"({"hair": {"sections": {}}})", "hair.sections", "expected an array");
  expectError(R"({"motion": {"keyframes": [5]}})", "motion.keyframes[0]", "expected an object");
}

TEST(SceneJsonErrors, OverflowToInfinityRejected) {
  expectError(R"({"hair": {"style": {"length": 1e999}}})", "hair.style.length",
              "expected a finite number");
  expectError(R"({"physics": {"gravity": [0, -1e999, 0]}})", "physics.gravity[1]",
              "expected a finite number");
  expectError(R"({"motion": {"keyframes": [{"time": 0}, {"time": 1e400}]}})",
              "motion.keyframes[1].time", "expected a finite number");
}

TEST(SceneJsonErrors, NegativeLengthNamesRange) {
  expectError(R"({"hair": {"style": {"length": -1}}})", "hair.style.length",
              "expected a number in [0.005, 3] m, got -1");
}

TEST(SceneJsonErrors, ComponentOutOfRangeNamesIndex) {
  expectError(R"({"physics": {"gravity": [0, -200, 0]}})", "physics.gravity[1]",
              "expected a number in [-100, 100] m/s^2, got -200");
  expectError(R"({"hair": {"color": [0.5, 0.5, 1.5]}})", "hair.color[2]", "in [0, 1]");
}

TEST(SceneJsonErrors, AbsurdStrandCount) {
  expectError(R"({"hair": {"strands": 1e12}})", "hair.strands",
              "expected an integer in [1, 2000000], got 1000000000000");
  expectError(R"({"hair": {"strands": 99999999999999999999999}})", "hair.strands",
              "expected an integer");
}

TEST(SceneJsonErrors, StripsExceedStrands) {
  expectError(R"({"hair": {"strands": 100, "strips": 200}})", "hair.strips",
              "expected at most hair.strands (100), got 200");
  // the default strip count does not fit a small strand count either
  expectError(R"({"hair": {"strands": 100}})", "hair.strips", "(the default)");
}

TEST(SceneJsonErrors, ClustersExceedStrands) {
  expectError(R"({"hair": {"strands": 100, "strips": 50, "clusters_per_strip": 3}})",
              "hair.clusters_per_strip", "at most hair.strands (100)");
}

TEST(SceneJsonErrors, MinNodesAboveMaxNodes) {
  expectError(R"({"hair": {"min_nodes": 20, "max_nodes": 10}})", "hair.min_nodes",
              "expected at most hair.max_nodes (10), got 20");
}

TEST(SceneJsonErrors, KeyframesNotIncreasing) {
  expectError(R"({"motion": {"keyframes": [{"time": 0}, {"time": 1}, {"time": 1}]}})",
              "motion.keyframes[2].time", "strictly increase");
  expectError(R"({"motion": {"keyframes": [{"time": -1}]}})", "motion.keyframes[0].time",
              "expected a number in [0, 1000000] s");
}

TEST(SceneJsonErrors, KeyframesRequiredForKeyframeMotion) {
  expectError(R"({"motion": {"kind": "keyframes"}})", "motion.keyframes",
              "expected at least one keyframe");
}

TEST(SceneJsonErrors, BadEnumString) {
  expectError(R"({"hair": {"style": {"kind": "spiral"}}})", "hair.style.kind",
              "expected one of: straight, wavy, curly; got \"spiral\"");
  expectError(R"({"motion": {"kind": 1}})", "motion.kind", "expected one of: still, nod, shake");
  expectError(R"({"simulation": {"lod": "strand"}})", "simulation.lod",
              "expected one of: strands, clusters, strips, auto");
  expectError(R"({"physics": {"collision_surface": "sdf"}})", "physics.collision_surface",
              "expected one of: mesh, field, auto; got \"sdf\"");
  expectError(R"({"physics": {"hair_hair": "grid"}})", "physics.hair_hair",
              "expected one of: pairs, volume, off; got \"grid\"");
  expectError(R"({"physics": {"hair_collision": false}})", "physics.hair_collision",
              "replaced by physics.hair_hair");
  expectError(R"({"physics": {"hair_friction": 2}})", "physics.hair_friction", "[0, 1]");
  expectError(R"({"physics": {"hair_stiffness": -0.1}})", "physics.hair_stiffness", "[0, 1]");
  expectError(R"({"physics": {"hair_density_tolerance": 11}})", "physics.hair_density_tolerance",
              "[0, 10]");
  expectError(R"({"physics": {"hair_volume_cell": 1}})", "physics.hair_volume_cell", "[0, 0.5]");
  expectError(R"({"physics": {"hair_tolerance": "a"}})", "physics.hair_tolerance", "number");
  expectError(R"({"physics": {"field_spacing": 0}})", "physics.field_spacing", "[0.0005, 0.05]");
}

TEST(SceneJsonErrors, IntegerGivenFraction) {
  expectError(R"({"physics": {"substeps": 2.5}})", "physics.substeps",
              "expected an integer in [1, 1000], got 2.5");
}

TEST(SceneJsonErrors, SeedMustBeUnsigned32) {
  expectError(R"({"seed": -1})", "seed", "expected an integer in [0, 4294967295], got -1");
  expectError(R"({"seed": 4294967296})", "seed", "expected an integer");
  expectError(R"({"wind": {"seed": 0.5}})", "wind.seed", "expected an integer");
}

TEST(SceneJsonErrors, WindDirectionMustBeNonzero) {
  expectError(R"({"wind": {"direction": [0, 0, 0]}})", "wind.direction",
              "expected a nonzero vector");
}

TEST(SceneJsonErrors, EllipsoidNeedsPositiveRadii) {
  expectError(R"({"head": {"ellipsoid_center": [0, 0, 0]}})", "head.ellipsoid_radii",
              "required when the head has a collision ellipsoid");
  expectError(R"({"head": {"ellipsoid_radii": [0.1, 0, 0.1]}})", "head.ellipsoid_radii[1]",
              "expected a number in (0, 10] m");
}

TEST(SceneJsonErrors, SectionStripsOutOfRange) {
  expectError(R"({"hair": {"strips": 10, "strands": 100, "clusters_per_strip": 1,
      "sections": [{"first_strip": 0, "last_strip": 10}]}})",
              "hair.sections[0].last_strip", "expected an integer in [0, 9], got 10");
  expectError(R"({"hair": {"sections": [{"first_strip": 5, "last_strip": 4}]}})",
              "hair.sections[0].last_strip", "expected at least first_strip (5)");
}

TEST(SceneJsonErrors, CameraSizeMustBeEven) {
  expectError(R"({"camera": {"width": 1281}})", "camera.width",
              "expected an even integer in [16, 16384], got 1281");
  expectError(R"({"camera": {"height": 8}})", "camera.height",
              "expected an even integer in [16, 16384], got 8");
  expectError(R"({"camera": {"height": 720.5}})", "camera.height", "expected an even integer");
  expectError(R"({"camera": {"width": 20000}})", "camera.width", "in [16, 16384], got 20000");
}

TEST(SceneJsonErrors, CameraFieldRanges) {
  expectError(R"({"camera": {"fov_deg": 170}})", "camera.fov_deg",
              "expected a number in (1, 170) degrees, got 170");
  expectError(R"({"camera": {"fov_deg": 1}})", "camera.fov_deg", "(1, 170)");
  expectError(R"({"camera": {"near": 0}})", "camera.near", "expected a number in (0, ");
  expectError(R"({"camera": {"up": [0, 0, 0]}})", "camera.up", "expected a nonzero vector");
  expectError(R"({"camera": {"position": [0, 1e5, 0]}})", "camera.position[1]",
              "expected a number in");
}

TEST(SceneJsonErrors, CameraNearNotBelowFar) {
  expectError(R"({"camera": {"near": 5, "far": 5}})", "camera.far",
              "expected more than camera.near (5 m), got 5");
  // the order in the file does not matter
  expectError(R"({"camera": {"far": 1, "near": 2}})", "camera.far", "camera.near (2 m), got 1");
  expectError(R"({"camera": {"near": 200}})", "camera.far", "got 100 (the default)");
}

TEST(SceneJsonErrors, CameraPositionEqualsTarget) {
  expectError(R"({"camera": {"position": [0, -0.1, 0]}})", "camera.target",
              "expected a point other than position ([0, -0.1, 0])");
  expectError(R"({"camera": {"keyframes": [{"time": 0, "position": [1, 2, 3]},
      {"time": 1, "position": [1, 2, 3], "target": [1, 2, 3]}]}})",
              "camera.keyframes[1].target", "expected a point other than position ([1, 2, 3])");
  // a key's defaults: position [0, 0, 1], target [0, 0, 0]
  expectError(R"({"camera": {"keyframes": [{"position": [0, 0, 0]}]}})",
              "camera.keyframes[0].target", "other than position");
}

TEST(SceneJsonErrors, CameraKeyframesNotIncreasing) {
  expectError(R"({"camera": {"keyframes": [{"time": 0}, {"time": 1}, {"time": 1}]}})",
              "camera.keyframes[2].time", "strictly increase, got 1");
  expectError(R"({"camera": {"keyframes": [{"time": 2}, {"time": 1}]}})",
              "camera.keyframes[1].time", "after the previous keyframe's (2 s)");
}

TEST(SceneJsonErrors, CameraKeyframesWrongType) {
  expectError(R"({"camera": {"keyframes": [{"time": 0}, 5]}})", "camera.keyframes[1]",
              "expected an object, got 5");
  expectError(R"({"camera": {"keyframes": [{"time": 0, "fov_deg": "wide"}]}})",
              "camera.keyframes[0].fov_deg", "expected a number in (1, 170) degrees, got \"wide\"");
  expectError(R"({"camera": {"keyframes": [{"time": 0}, {"time": 1}, {"time": 2, "fov_deg": 0}]}})",
              "camera.keyframes[2].fov_deg", "(1, 170)");
  expectError(R"({"camera": {"keyframes": {"time": 0}}})", "camera.keyframes",
              "expected an array of objects");
  expectError(R"({"camera": {"keyframes": [{"time": 0, "position": [0, 1]}]}})",
              "camera.keyframes[0].position", "expected an array of 3 numbers");
  expectError(R"({"camera": {"keyframes": [{"tme": 0}]}})", "camera.keyframes[0].tme",
              "unknown field; expected one of: time, position, target, fov_deg");
}

TEST(SceneJsonErrors, CameraKeyframesAtMost10000) {
  std::string keys;
  for (int i = 0; i <= 10000; ++i)
    keys += (i ? ", {\"time\": " : "{\"time\": ") + std::to_string(i) + "}";
  expectError(R"({"camera": {"keyframes": [)" + keys + "]}}", "camera.keyframes",
              "expected at most 10000 keyframes, got an array of 10001 values");
}

TEST(SceneJsonErrors, UnknownFieldInCameraAndLod) {
  expectError(R"({"camera": {"fov": 40}})", "camera.fov",
              "unknown field; expected one of: width, height, up, near, far, position, target, "
              "fov_deg, keyframes");
  expectError(R"({"lod": {"strip_max_pixels": 40}})", "lod.strip_max_pixels",
              "unknown field; expected one of: strip_max_px, cluster_max_px, height_weight");
  expectError(R"({"lod": 3})", "lod", "expected an object, got 3");
}

TEST(SceneJsonErrors, LodThresholdsOrdered) {
  expectError(R"({"lod": {"strip_max_px": 300, "cluster_max_px": 300}})", "lod.cluster_max_px",
              "expected more than lod.strip_max_px (300), got 300");
  expectError(R"({"lod": {"strip_max_px": 400}})", "lod.cluster_max_px", "got 260 (the default)");
  expectError(R"({"lod": {"strip_max_px": 0}})", "lod.strip_max_px",
              "expected a number in (0, 1000000] pixels, got 0");
  expectError(R"({"lod": {"strip_max_force": 0.02}})", "lod.cluster_max_force",
              "expected at least lod.strip_max_force (0.02 N), got 0.0175 (the default)");
  expectError(R"({"lod": {"strip_max_force": -1}})", "lod.strip_max_force",
              "expected a number in [0, 1000] N, got -1");
}

TEST(SceneJsonErrors, LodFieldRanges) {
  expectError(R"({"lod": {"ring_points": 2}})", "lod.ring_points",
              "expected an integer in [3, 16], got 2");
  expectError(R"({"lod": {"ring_points": 4.5}})", "lod.ring_points", "expected an integer");
  expectError(R"({"lod": {"max_depth": 5}})", "lod.max_depth", "in [0, 4], got 5");
  expectError(R"({"lod": {"hybrid": 0}})", "lod.hybrid", "in [1, 64], got 0");
  expectError(R"({"lod": {"height_weight": 2}})", "lod.height_weight", "in [0, 1.9], got 2");
  expectError(R"({"lod": {"hysteresis": 0.95}})", "lod.hysteresis", "in [0, 0.9]");
  expectError(R"({"lod": {"min_frames": -1}})", "lod.min_frames", "in [0, 10000]");
  expectError(R"({"lod": {"fade_frames": 1001}})", "lod.fade_frames", "in [0, 1000]");
  expectError(R"({"lod": {"occluder_scale": 1.5}})", "lod.occluder_scale", "in [0, 1]");
  expectError(R"({"lod": {"frustum_margin": 11}})", "lod.frustum_margin", "in [0, 10] m");
  expectError(R"({"lod": {"pixels_per_edge": 0}})", "lod.pixels_per_edge",
              "in (0, 1000] pixels, got 0");
  expectError(R"({"lod": {"hybrid_spread": 0.1}})", "lod.hybrid_spread", "in [0, 0.05] m");
}

// ---------------------------------------------------------------------------------------
// files

TEST(SceneFile, MissingFileThroughReadScene) {
  const std::string path = (tmpDir("missing") / "no-such-scene.json").string();
  try {
    readScene(path);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-scene.json"), std::string::npos) << e.what();
  }
}

TEST(SceneFile, ErrorsNameThePath) {
  const fs::path p = tmpDir("errors") / "broken.json";
  writeText(p, R"({"hair": {"style": {"length": -1}}})");
  try {
    readScene(p.string());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(p.string() + ": hair.style.length: ", 0), 0u) << e.what();
  }
}

TEST(SceneFile, RelativePathsResolvedAgainstSceneFolder) {
  const fs::path d = tmpDir("relative");
  const fs::path p = d / "my-scene.json";
  writeText(p, R"({"head": {"mesh": "meshes/head.obj"}, "hair": {"file": "/abs/rest.hair"}})");
  const SceneDesc s = readScene(p.string());
  EXPECT_EQ(s.source, p.string());
  EXPECT_EQ(s.name, "my-scene");  // no "name": the file's stem
  EXPECT_EQ(fs::path(s.head.mesh), (d / "meshes" / "head.obj").lexically_normal());
  EXPECT_EQ(s.hair.file, "/abs/rest.hair");  // absolute: unchanged

  writeText(p, R"({"name": "given", "hair": {"file": "../rest.hair"}})");
  const SceneDesc t = readScene(p.string());
  EXPECT_EQ(t.name, "given");
  EXPECT_EQ(t.head.mesh, "");  // built-in head stays built-in
  EXPECT_EQ(fs::path(t.hair.file), (d.parent_path() / "rest.hair").lexically_normal());
}

TEST(SceneFile, BodyPathResolvedButBuiltInNameKept) {
  const fs::path d = tmpDir("body");
  const fs::path p = d / "scene.json";
  writeText(p, R"({"body": {"mesh": "meshes/torso.obj"}})");
  EXPECT_EQ(fs::path(readScene(p.string()).body.mesh),
            (d / "meshes" / "torso.obj").lexically_normal());
  writeText(p, R"({"body": {"mesh": "shoulders"}})");
  EXPECT_EQ(readScene(p.string()).body.mesh, "shoulders");
}

TEST(SceneFile, ShouldersJsonIsTheDefaultSceneWithTheBuiltInBody) {
  const SceneDesc s = readScene(sourceFile("scenes/shoulders.json"));
  SceneDesc expected;
  expected.source = sourceFile("scenes/shoulders.json");
  expected.name = "shoulders";
  expected.body.mesh = "shoulders";
  expectSameScene(s, expected);
}

TEST(SceneFile, DefaultJsonIsTheDefaultScene) {
  const SceneDesc s = readScene(sourceFile("scenes/default.json"));
  SceneDesc expected;
  expected.source = sourceFile("scenes/default.json");
  expectSameScene(s, expected);
  EXPECT_EQ(sceneToJson(s), sceneToJson(SceneDesc{}));
}

TEST(SceneFile, Fig1LongCurlyRedParses) {
  const SceneDesc s = readScene(sourceFile("scenes/fig1-long-curly-red.json"));
  EXPECT_EQ(s.hair.style.kind, StyleKind::Curly);
  EXPECT_EQ(s.hair.style.length, 0.45f);
  EXPECT_EQ(s.hair.style.angle_deg, 35.0f);
  EXPECT_EQ(s.hair.style.period, 0.045f);
  EXPECT_EQ(s.hair.color[0], 0.32f);
  EXPECT_EQ(s.hair.color[1], 0.06f);
  EXPECT_EQ(s.hair.color[2], 0.02f);
  EXPECT_TRUE(s.physics.sag_free);
  EXPECT_EQ(s.physics.integrator, PhysicsDesc::Integrator::Implicit);
  EXPECT_EQ(s.physics.k_phi, 8e-4f);
  EXPECT_EQ(s.simulation.lod, "strands");
  EXPECT_EQ(s.wind.speed, 3.0f);
  EXPECT_EQ(s.wind.gust_strength, 1.5f);
  const Vec3 dir = Vec3(0.4f, 0.1f, -1.0f).normalized();
  EXPECT_NEAR((s.wind.direction - dir).norm(), 0.0f, 1e-6f);
  EXPECT_EQ(s.motion.kind, MotionKind::Still);
  EXPECT_EQ(s.simulation.frames, 240);
  EXPECT_EQ(s.hair.strands, 8045);
}

TEST(SceneFile, Fig2ShortWavyBrownParses) {
  const SceneDesc s = readScene(sourceFile("scenes/fig2-short-wavy-brown.json"));
  EXPECT_EQ(s.hair.style.kind, StyleKind::Wavy);
  EXPECT_EQ(s.hair.style.length, 0.12f);
  EXPECT_EQ(s.hair.style.angle_deg, 26.0f);
  EXPECT_EQ(s.hair.style.period, 0.03f);
  EXPECT_EQ(s.hair.style.variation, 0.1f);
  EXPECT_EQ(s.hair.color[0], 0.10f);
  EXPECT_EQ(s.hair.color[1], 0.055f);
  EXPECT_EQ(s.hair.color[2], 0.028f);
  EXPECT_TRUE(s.physics.sag_free);
  EXPECT_EQ(s.wind.speed, 0.5f);
  EXPECT_EQ(s.motion.kind, MotionKind::Nod);
  EXPECT_EQ(s.motion.amplitude_deg, 15.0f);
  EXPECT_EQ(s.motion.frequency, 0.6f);
  EXPECT_EQ(s.simulation.frames, 240);
}

}  // namespace
}  // namespace hairlod::io

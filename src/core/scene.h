#pragma once
// SceneDesc: the plain description of a scene as parsed from JSON (docs/scene-format.md).
// Every field has a default; the default SceneDesc is the built-in benchmark head
// (paper §8.2: 8045 strands = 519 clusters = 173 strips, long wavy hair, light wind).
// Units: metres, seconds, kilograms, degrees where a name ends in _deg.

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/types.h"

namespace hairlod {

enum class StyleKind : std::uint8_t { Straight, Wavy, Curly };
const char* styleKindName(StyleKind k);

/// How a section of hair is shaped at rest (paper §3.8).
struct StyleDesc {
  StyleKind kind = StyleKind::Wavy;
  float length = 0.38f;            // m, hair length from root to tip
  float length_variation = 0.08f;  // relative spread of per-strand length (uniform ±)
  float angle_deg = 22.0f;         // rest bend φ0 per node for wavy and curly (0..90)
  float period = 0.04f;            // m, length of one wave (wavy) or one turn (curly)
  float variation = 0.3f;          // tip/root ratio - 1 of the angle and segment length
  float lift_deg = 20.0f;          // angle of the first segment above the scalp
  float droop = 1.0f;              // how fast the rest shape turns down with the head (0..4)
  float layer_gap = 0.008f;        // m, how far the hair from the parting lies over the lowest
  float jitter_deg = 3.0f;         // per-strand random change of the rest angles
  float smoothness = 0.025f;       // m, longest segment for straight hair
};

/// A style for a range of strips (sections), overriding hair.style there.
struct SectionStyle {
  int first_strip = 0;  // inclusive
  int last_strip = 0;   // inclusive
  StyleDesc style;
};

struct KeyframeDesc {
  float time = 0.0f;           // s
  Vec3 rotation_deg{0, 0, 0};  // XYZ Euler angles of the head, degrees
  Vec3 translation{0, 0, 0};   // m
};

enum class MotionKind : std::uint8_t { Still, Nod, Shake, Keyframes };
const char* motionKindName(MotionKind k);

/// The head's rigid motion; the roots follow it.
struct MotionDesc {
  MotionKind kind = MotionKind::Still;
  float amplitude_deg = 20.0f;          // nod (about x) or shake (about y) amplitude
  float frequency = 0.8f;               // Hz
  float ramp = 0.5f;                    // s, amplitude eases in over this time
  std::vector<KeyframeDesc> keyframes;  // kind == Keyframes, times increasing
};

/// Wind: a steady flow plus gusts that vary in space and time.
struct WindDesc {
  Vec3 direction{0.0f, 0.0f, -1.0f};  // toward which the air moves (normalised on load)
  float speed = 1.0f;                 // m/s steady speed
  float gust_strength = 0.6f;         // m/s amplitude of the gusts
  float gust_frequency = 0.7f;        // Hz
  float gust_scale = 0.6f;            // m, spatial wavelength of the gusts
  std::uint32_t seed = 7;
};

struct PhysicsDesc {
  Vec3 gravity{0.0f, -9.81f, 0.0f};   // m/s^2
  float hair_linear_density = 0.01f;  // kg per metre of skeleton (the same at every level): a
                                      //   node weighs the hair half a segment each side of it
  float k_phi = 1.2e-4f;      // N·m/rad², angular spring on the bend φ (core/rod_energy.h)
  float k_theta = 1.2e-4f;    // N·m/rad², angular spring on the azimuth θ (as arc)
  float k_root = 4.0e-4f;     // N·m/rad², spring holding the first segment to the scalp
  float bend_damping = 0.0f;  // N·m·s/rad², damping of the joints' rates of turn (0: off),
                              //   always taken implicitly
  // how the skeletons are stepped: the paper's classic RK4 (explicit: sub-steps are added
  // where stiff springs need them) or a linearly implicit Euler step with the springs'
  // stiffness in a banded solve per skeleton (stable at the scene's sub-steps however stiff)
  enum class Integrator : std::uint8_t { Rk4, Implicit };
  Integrator integrator = Integrator::Rk4;
  // sag-free styling (style/sag_free.h): the springs' rest bends solved at build so that the
  // styled shape hangs still under gravity (physics.gravity, the head at rest), a joint's rest
  // bend moved at most sag_free_limit (bend-vector units, 2·tan(φ/2): 2 is a quarter turn)
  // from the styled one; what a joint cannot hold settles onto the head. false: the springs'
  // rest is the styled shape itself, which then sags under gravity
  bool sag_free = false;
  float sag_free_limit = 2.0f;
  float air_drag = 5.0e-4f;         // N·s/m per node, drag toward the wind velocity (air damping)
  float friction = 0.3f;            // Coulomb friction against the head and body
  float collision_offset = 0.002f;  // m, hair keeps this far outside the head and body surfaces
  // what hair collides with: the meshes themselves (exact, the hierarchy's queries) or their
  // signed distance fields sampled on a grid (fast, approximate; collide/distance_field.h),
  // which keep the drawn hair as far out as the meshes at every level (ARCHITECTURE.md,
  // "Distance fields"). A scene's "auto" reads as the fields.
  enum class CollisionSurface : std::uint8_t { Mesh, Field };
  CollisionSurface collision_surface = CollisionSurface::Field;
  float field_spacing = 0.003f;  // m, the distance field's grid spacing
  // hair–hair: pairs of swept-sphere volumes (paper §5.3, collide/hair_grid.h), the hair as a
  // density on a grid (collide/hair_density.h), or none
  enum class HairHair : std::uint8_t { Pairs, Volume, Off };
  HairHair hair_hair = HairHair::Volume;
  float hair_damping = 1.0f;       // pairs: fraction of the speed of hair into other hair removed
  float hair_max_push = 0.002f;    // m, the most hair–hair moves a node per frame
  float hair_tolerance = 0.0005f;  // m, pairs: overlap beyond the rest overlap not pushed out
  float hair_friction = 0.1f;      // friction between hair: pairs, the Coulomb coefficient; volume,
                               //   the fraction a frame the velocity is drawn to the hair around
  float hair_stiffness = 0.1f;  // volume: the fraction of the excess packing relaxed a frame
  float hair_density_tolerance = 0.5f;  // volume: packed beyond the hair's median rest density
                                        //   × (1 + this)
  float hair_volume_cell = 0.0f;        // m, volume: the grid's cell (0: the mean segment length)
  bool strand_groups = true;            // strands meet other hair as their cluster's group volume
                                        //   (false: every strand segment its own volume)
  int substeps = 4;   // RK4 steps per frame (at least; more where needed for stability)
  float fps = 30.0f;  // frames per second
};

struct HeadDesc {
  std::string mesh;                // "" = built-in procedural head, else an OBJ path
  float scale = 1.0f;              // applied to the OBJ
  Vec3 offset{0, 0, 0};            // m, applied to the OBJ after scale
  bool has_ellipsoid = false;      // collision ellipsoid given explicitly
  Vec3 ellipsoid_center{0, 0, 0};  // m, head frame
  Vec3 ellipsoid_radii{0, 0, 0};   // m
  // the scalp: angular distance from the parting point at which the hairline lies
  float hairline_front_deg = 8.0f;
  float hairline_side_deg = 95.0f;
  float hairline_back_deg = 125.0f;
  float part_elevation_deg = 50.0f;  // elevation of the parting point toward the face
};

/// An optional body under the head (shoulders), a collision mesh for hair falling onto it.
struct BodyDesc {
  std::string mesh;      // "" = none, "shoulders" = the built-in body, else an OBJ path
  float scale = 1.0f;    // applied to the mesh (built-in or OBJ)
  Vec3 offset{0, 0, 0};  // m, applied after scale
};

struct HairDesc {
  std::string file;                 // optional .hair rest shape, "" = generated
  float file_scale = 1.0f;          // applied to the .hair points (e.g. 0.01 for cm)
  Vec3 file_rotation_deg{0, 0, 0};  // XYZ Euler angles applied to the .hair points after scale
  Vec3 file_offset{0, 0, 0};        // m, applied after rotation
  // nodes of a section built from the file: from the curves' own detail (their turning, at
  // most one node per file point) or, as for generated hair, from the style's rule
  enum class FileNodes : std::uint8_t { Detail, Style };
  FileNodes file_nodes = FileNodes::Detail;
  int strands = 8045;
  int strips = 173;
  int clusters_per_strip = 3;
  StyleDesc style;
  std::vector<SectionStyle> sections;
  float strand_radius = 4.0e-5f;         // m
  float cluster_radius_top = 0.004f;     // m
  float cluster_radius_bottom = 0.007f;  // m
  int min_nodes = 8;
  int max_nodes = 40;
  float color[3] = {0.1f, 0.055f, 0.028f};  // linear RGB
};

/// One camera keyframe (times increasing); between keys position, target and field of
/// view follow a C¹ cubic Hermite curve (Catmull–Rom tangents), like the head keyframes.
struct CameraKeyDesc {
  float time = 0.0f;                // s
  Vec3 position{0.0f, 0.0f, 1.0f};  // m, world frame
  Vec3 target{0.0f, 0.0f, 0.0f};    // m, world frame
  float fov_deg = 40.0f;            // vertical field of view
};

/// The camera that level-of-detail selection (and later rendering) looks through.
struct CameraDesc {
  int width = 1280;  // image size, pixels
  int height = 720;
  Vec3 up{0.0f, 1.0f, 0.0f};
  float near = 0.01f;  // m, clip planes
  float far = 100.0f;
  // a fixed camera, used when there are no keyframes
  Vec3 position{0.35f, 0.10f, -0.55f};
  Vec3 target{0.0f, -0.10f, 0.0f};
  float fov_deg = 40.0f;
  // if non-empty, they drive the camera; the default zooms out from a close-up of the
  // back of the head (0.5 m) to far away (10 m) over 8 s (the paper's Table 1 scenario)
  std::vector<CameraKeyDesc> keyframes = defaultCameraPath();

  static std::vector<CameraKeyDesc> defaultCameraPath();
};

/// Level-of-detail selection, transitions and geometry (paper §3.4–3.7, §4.2, §7).
struct LodDesc {
  // distance test: screen length in pixels of the line from a section's first to its last
  // node, weighted by root height; at most strip_max_px → strip, at most cluster_max_px →
  // clusters, above → strands
  float strip_max_px = 90.0f;
  float cluster_max_px = 260.0f;
  float height_weight = 0.6f;  // screen length × (1 + height_weight·(root_height − 0.5))
  // motion test: the largest net force on any node of the section (N); at most
  // strip_max_force → strip, at most cluster_max_force → clusters, above → strands
  float strip_max_force = 7.0e-3f;
  float cluster_max_force = 1.75e-2f;
  float hysteresis = 0.15f;      // a switch needs the measure this far (relative) past a threshold
  int min_frames = 10;           // frames a section stays at a level before it may switch again
  int fade_frames = 6;           // frames over which the old level is cross-faded out
  float occluder_scale = 0.9f;   // occluding sphere radius / smallest collision ellipsoid radius
  float frustum_margin = 0.02f;  // m, a section this close outside the frustum still counts
  // geometry
  int ring_points = 4;            // control points around each cluster node (the paper's m)
  int max_depth = 3;              // most subdivision levels of a curve or surface
  float pixels_per_edge = 12.0f;  // subdivide until an edge along the hair is about this long
  int hybrid = 1;                 // rendered strands per simulated strand (1: no hybrid)
  float hybrid_spread = 0.0015f;  // m, radius around its skeleton a rendered strand's root lies
};

struct SimulationDesc {
  int frames = 240;
  std::string lod = "auto";  // strands | clusters | strips | auto
};

/// How frames are rendered (paper §6; src/render). The image size is camera.width × height
/// (the same pixels level-of-detail selection measures). Colours are linear RGB in [0, 1].
struct RenderDesc {
  // background: a vertical gradient from bottom to top (equal colours: a solid colour)
  Vec3 background_top{0.30f, 0.33f, 0.38f};
  Vec3 background_bottom{0.07f, 0.07f, 0.08f};
  // hair: hair.color at the root, tip_color at the tip, each strand's brightness varied;
  // without a tip_color the tip is the hair's own colour a little lighter (tipColor())
  std::optional<Vec3> tip_color;
  float color_variation = 1.0f;  // scales the model's per-strand brightness jitter (0: none)
  Vec3 head_color{0.72f, 0.52f, 0.42f};
  // lights: directions point from the head toward the light; the key light casts shadows
  Vec3 light_direction{0.4f, 0.8f, -0.6f};
  Vec3 light_color{1.0f, 0.96f, 0.9f};
  float light_intensity = 0.85f;
  Vec3 fill_direction{-0.7f, 0.2f, -0.5f};
  float fill_intensity = 0.25f;
  float ambient = 0.08f;
  // Kajiya–Kay: a primary highlight shifted toward the tip, a secondary coloured one
  // shifted toward the root (Marschner's R and TRT lobes, as Scheuermann approximates them)
  float specular = 0.35f;
  float specular_secondary = 0.25f;
  float shininess = 120.0f;
  float shininess_secondary = 30.0f;
  float highlight_shift = 0.08f;  // tangent shift along the normal (R: −, TRT: +)
  // strands and surfaces
  float strand_width_px = 1.0f;  // drawn width of a strand (≤ 1: lines, else ribbons)
  // who rasterises the strands: GL (lines or ribbons), the CPU (render/strand_raster.h, the
  // same samples; for software GL, whose line rasteriser is the frame's bottleneck), or
  // auto: the CPU where GL is a software renderer (llvmpipe), GL otherwise
  enum class StrandRaster : std::uint8_t { Auto, Gl, Cpu };
  StrandRaster strand_raster = StrandRaster::Auto;
  float surface_strand_density = 1.0f;  // strand lines per strand a cluster or strip stands for
                                        //   in its alpha texture (scaled to its width)
  // opacity shadow maps (Kim & Neumann 2001) from the key light
  bool shadows = true;
  int shadow_layers = 16;       // 8..32 slices along the light
  int shadow_map_size = 512;    // texels square (opacity per texel scales with it)
  float strand_opacity = 0.5f;  // opacity one strand adds to a shadow-map texel it crosses
  // quality
  int msaa = 4;                   // samples: 1 (off), 2 or 4
  int motion_blur_subframes = 1;  // sub-frames accumulated per frame (1: no motion blur)
  float shutter = 0.5f;           // fraction of the frame the shutter is open
  bool overlay = false;           // tint each section by its level (strip red, cluster green,
                                  //   strand blue)
};

struct SceneDesc {
  std::string name = "default";
  std::string source;  // path it was read from, "" for built-in
  std::uint32_t seed = 1;
  HeadDesc head;
  BodyDesc body;
  HairDesc hair;
  PhysicsDesc physics;
  WindDesc wind;
  MotionDesc motion;
  CameraDesc camera;
  LodDesc lod;
  SimulationDesc simulation;
  RenderDesc render;
};

/// The colour drawn at the tips: render.tip_color, or without one hair.color a fifth lighter
/// (the built-in brown's tip), each channel at most 1.
inline Vec3 tipColor(const SceneDesc& s) {
  if (s.render.tip_color) return *s.render.tip_color;
  const float* c = s.hair.color;
  return Vec3(std::min(1.2f * c[0], 1.0f), std::min(1.2f * c[1], 1.0f),
              std::min(1.2f * c[2], 1.0f));
}

}  // namespace hairlod

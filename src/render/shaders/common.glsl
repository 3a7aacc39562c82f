// Shared by every hairlod shader (the backend puts `#version 450 core` and its defines
// first). Colours are linear; the frame is gamma-encoded when it is written.

layout(std140, binding = 0) uniform Frame {
  mat4 view_proj;        // world → camera clip
  mat4 light_view_proj;  // world → key light clip (orthographic; z over the hair's depth)
  mat4 head_model;       // head frame → world
  vec4 camera_pos;       // xyz
  vec4 key_dir;          // xyz unit toward the key light
  vec4 key_color;        // rgb × intensity
  vec4 fill_dir;
  vec4 fill_color;
  vec4 root_color;       // rgb; w: ambient
  vec4 tip_color;
  vec4 head_color;
  vec4 bg_top;
  vec4 bg_bottom;
  vec4 spec;      // x primary, y secondary strength, z primary, w secondary shininess
  vec4 params;    // x highlight shift, y strand opacity, z shadows on (0/1), w head opacity
  vec4 shadow;    // x layers, y shadow texel size (m), z layer bias, w surface strand density
  vec4 view;      // x width, y height, z strand width (px), w MSAA samples
  vec4 misc;      // x overlay on (0/1), y strand coverage (≤ 1), z accumulate weight
  vec4 deep;      // x opacity map size (texels), y head caster offset (light depth, [0, 1])
};

// one rendered strand curve (std430: five scalars, 20 bytes a curve)
struct Curve {
  float brightness;
  float alpha;
  uint flags;  // bits 0-1 level, bit 2 fading out
  uint first;  // first point
  uint count;  // points
};
// one strip or cluster surface piece
struct Piece {
  float alpha;
  uint flags;
  float shadow_opacity;  // opacity a fragment adds to the shadow maps (strands it stands for)
  float texture_scale;   // texture repeats across the piece (strands it shows)
};
layout(std430, binding = 0) readonly buffer Curves { Curve curves[]; };
layout(std430, binding = 1) readonly buffer Pieces { Piece pieces[]; };

layout(binding = 0) uniform sampler2DArray opacity_maps;  // 4 layers per array slice
layout(binding = 1) uniform sampler2D strand_texture;     // rgb brightness, a coverage
layout(binding = 3) uniform sampler2D shadow_start;       // light depth where the layers start

vec3 overlayColor(uint level) {
  return level == 0u ? vec3(0.9, 0.15, 0.1) : level == 1u ? vec3(0.15, 0.8, 0.15)
                                                          : vec3(0.15, 0.35, 0.95);
}

// Where light depth z (in [0, 1] over the hair's depth) falls among the opacity layers at
// light texture coordinate uv, in layers: boundary i lies ((i + 1) / layers)² of the depth
// behind the start of the hair there (gl_shadow.h), so the layers are finest where the
// light enters the hair.
float layerCoordinate(vec2 uv, float z) {
  return sqrt(max(z - textureLod(shadow_start, uv, 0.0).r, 0.0)) * shadow.x;
}

// the opacity in front of a world point along the key light (Kim & Neumann 2001, with
// layers that start at the hair, after Yuksel & Keyser 2008): map i holds the opacity of
// everything nearer the light than boundary i; between boundaries the opacity is
// interpolated linearly
float shadowOpacity(vec3 world) {
  if (params.z < 0.5) return 0.0;
  vec4 lc = light_view_proj * vec4(world, 1.0);
  vec3 l = lc.xyz * 0.5 + 0.5;
  if (any(lessThan(l.xy, vec2(0.0))) || any(greaterThan(l.xy, vec2(1.0)))) return 0.0;
  int layers = int(shadow.x);
  float z = layerCoordinate(l.xy, clamp(l.z, 0.0, 1.0)) - shadow.z;
  if (z <= 0.0) return 0.0;
  int i = min(int(floor(z)), layers);
  float f = z - float(i);
  float o0 = 0.0, o1 = 0.0;
  if (i > 0) o0 = textureLod(opacity_maps, vec3(l.xy, float((i - 1) / 4)), 0.0)[(i - 1) % 4];
  int j = min(i, layers - 1);
  o1 = textureLod(opacity_maps, vec3(l.xy, float(j / 4)), 0.0)[j % 4];
  return mix(o0, o1, i >= layers ? 0.0 : f);
}

float transmittance(vec3 world) {
  return exp(-shadowOpacity(world));
}

// the soft volume term: hair lit from behind its volume gets less (a half-Lambert on the
// volume normal N)
float volumeTerm(vec3 N, vec3 L) {
  return mix(0.35, 1.0, clamp(dot(N, L) * 0.5 + 0.5, 0.0, 1.0));
}

// Kajiya–Kay (1989) with two shifted highlights (Scheuermann 2004's take on Marschner's R
// and TRT lobes): diffuse ∝ sin(T, L), specular ∝ sin(T', H)^shininess. Returns x: the
// diffuse sin(T, L) (without the volume term), y: the white primary highlight, z: the
// hair-coloured secondary one (× 2, it multiplies the base colour)
vec3 kajiyaKayTerms(vec3 T, vec3 V, vec3 N, vec3 L) {
  float tl = dot(T, L);
  float diffuse = sqrt(max(1.0 - tl * tl, 0.0));
  vec3 H = normalize(L + V);
  vec3 t1 = normalize(T + params.x * N);
  vec3 t2 = normalize(T - 2.0 * params.x * N);
  float th1 = dot(t1, H), th2 = dot(t2, H);
  float s1 = pow(sqrt(max(1.0 - th1 * th1, 0.0)), spec.z);
  float s2 = pow(sqrt(max(1.0 - th2 * th2, 0.0)), spec.w);
  float facing = smoothstep(-0.1, 0.2, dot(L, N) + 0.3);
  return vec3(diffuse, spec.x * s1 * facing, 2.0 * spec.y * s2 * facing);
}

vec3 kajiyaKay(vec3 T, vec3 V, vec3 N, vec3 L, vec3 light, vec3 base) {
  vec3 k = kajiyaKayTerms(T, V, N, L);
  return light * (base * (k.x * volumeTerm(N, L) + k.z) + k.y);
}

vec3 shadeHair(vec3 world, vec3 T, vec3 N, vec3 base, float shadow_t) {
  vec3 V = normalize(camera_pos.xyz - world);
  vec3 c = base * root_color.w;
  c += shadow_t * kajiyaKay(T, V, N, key_dir.xyz, key_color.rgb, base);
  c += kajiyaKay(T, V, N, fill_dir.xyz, fill_color.rgb, base);
  return c;
}

#ifdef FRAGMENT_STAGE
// a hash of the pixel in [0, 1) (interleaved gradient noise, Jimenez 2014)
float pixelHash(vec2 p, float salt) {
  return fract(52.9829189 * fract(dot(p + salt, vec2(0.06711056, 0.00583715))));
}

// Coverage as an MSAA sample mask (stochastic transparency): alpha·samples samples, in a
// per-pixel rotated order; the old level of a cross-fade fills from the other end, so old
// (1 − b) and new (b) cover complementary samples and the fade keeps the hair's density.
// With one sample this is a per-pixel dither.
int coverageMask(float alpha, bool fading_out, float salt) {
  int S = int(view.w);
  float h = pixelHash(gl_FragCoord.xy, salt);
  if (S <= 1) return (fading_out ? (1.0 - h) < alpha : h < alpha) ? 1 : 0;
  int n = clamp(int(floor(alpha * float(S) + h)), 0, S);
  int rot = int(pixelHash(gl_FragCoord.yx, 7.0) * float(S));
  // n samples from the bottom (the old level of a fade: from the top), rotated by rot
  int all = (1 << S) - 1;
  int m = (1 << n) - 1;
  if (fading_out) m <<= S - n;
  return ((m << rot) | (m >> (S - rot))) & all;
}

#endif

vec4 encodeOutput(vec3 linear) {
  return vec4(pow(clamp(linear, 0.0, 1.0), vec3(1.0 / 2.2)), 1.0);
}

// A strand point's colour, shaded and gamma-encoded (strand.vert; the CPU strand path does
// the same in render/strand_shading.cpp, which must change with it): root to tip colour, the strand's brightness, the overlay, then
// Kajiya–Kay on the normal facing the viewer across the strand (a strand has no surface
// normal), shadowed. Shaded per point: a strand is a pixel wide and its points a few pixels
// apart, so per-fragment shading would cost many times as much for the same picture (on
// llvmpipe a 1-pixel line runs the fragment shader on whole 4×4 blocks).
vec3 strandPointColor(uint point, vec3 p, vec3 tangent, Curve c) {
  float u = float(point - c.first) / float(max(c.count, 2u) - 1u);
  vec3 base = mix(root_color.rgb, tip_color.rgb, u) * c.brightness;
  if (misc.x > 0.5) base = mix(base, overlayColor(c.flags & 3u), 0.75);
  vec3 T = normalize(tangent);
  vec3 V = normalize(camera_pos.xyz - p);
  vec3 N = normalize(V - dot(V, T) * T + vec3(1e-6));
  return encodeOutput(shadeHair(p, T, N, base, transmittance(p))).rgb;
}

// Opacity shadow maps in one pass: 4 layers per colour attachment (up to 8 attachments,
// additive blending). A fragment adds its opacity to every layer whose boundary lies
// behind it, so layer i holds the opacity of everything nearer the light than boundary i
// (((i + 1) / layers)² of the hair's depth behind where the hair starts, common.glsl).
// (The strands' opacity is added on the CPU: OpacityShadowMap::addStrands.)
#if defined(SURFACE)
in SurfaceData {
  vec3 world;
  vec2 uv;
  vec3 normal;
  vec3 ambient;
  vec3 key_diffuse;
  vec3 fill_diffuse;
  vec3 highlight;
  flat vec3 info;
  flat uint bits;
} v;
#else
in HeadData {
  vec3 world;
  vec3 normal;
} v;
#endif

// one output per array slice of the maps (the backend defines OPACITY_SLICES)
layout(location = 0) out vec4 o[OPACITY_SLICES];

vec4 slice(int j, float k, float a) {
  vec4 i = vec4(float(4 * j)) + vec4(0.0, 1.0, 2.0, 3.0);
  return a * step(vec4(k), i);
}

void main() {
#if defined(SURFACE)
  // a piece adds, per texel, the opacity of the strands it stands for spread over its
  // width (shadow_opacity), modulated by its strand texture (whose mean coverage it
  // divides out)
  vec4 tex = texture(strand_texture, vec2(v.uv.y * v.info.y, v.uv.x));
  float a = v.info.z * v.info.x * tex.a;
#else
  float a = params.w;  // the head is (nearly) opaque
#endif
  float z = gl_FragCoord.z;
#if !defined(SURFACE)
  z += deep.y;  // the head casts from a little behind its surface (gl_renderer.cpp)
#endif
  float k = floor(layerCoordinate(gl_FragCoord.xy / deep.x, clamp(z, 0.0, 1.0)));
  for (int j = 0; j < OPACITY_SLICES; ++j) o[j] = slice(j, k, a);
}

// Opacity shadow maps in one pass: 4 layers per colour attachment (up to 8 attachments,
// additive blending). A fragment adds its opacity to every layer whose boundary lies
// behind it, so layer i holds the opacity of everything nearer the light than
// (i + 1) / layers of the hair's depth.
#if defined(STRAND)
in VertexData {
  vec3 world;
  vec3 tangent;
  vec3 color;
  flat uint curve;
} v;
#elif defined(SURFACE)
in SurfaceData {
  vec3 world;
  vec3 tangent;
  vec2 uv;
  flat uint piece;
} v;
#else
in HeadData {
  vec3 world;
  vec3 normal;
} v;
#endif

layout(location = 0) out vec4 o0;
layout(location = 1) out vec4 o1;
layout(location = 2) out vec4 o2;
layout(location = 3) out vec4 o3;
layout(location = 4) out vec4 o4;
layout(location = 5) out vec4 o5;
layout(location = 6) out vec4 o6;
layout(location = 7) out vec4 o7;

vec4 slice(int j, float k, float a) {
  vec4 i = vec4(float(4 * j)) + vec4(0.0, 1.0, 2.0, 3.0);
  return a * step(vec4(k), i);
}

void main() {
#if defined(STRAND)
  // a strand adds its opacity to each texel it crosses (cross-fades weight it)
  float a = params.y * curves[v.curve].alpha;
#elif defined(SURFACE)
  // a piece adds, per texel, the opacity of the strands it stands for spread over its
  // width (shadow_opacity), modulated by its strand texture (whose mean coverage it
  // divides out)
  Piece p = pieces[v.piece];
  vec4 tex = texture(strand_texture, vec2(v.uv.y * p.texture_scale, v.uv.x));
  float a = p.shadow_opacity * p.alpha * tex.a;
#else
  float a = params.w;  // the head is (nearly) opaque
#endif
  float k = floor(clamp(gl_FragCoord.z, 0.0, 1.0) * shadow.x);
  o0 = slice(0, k, a);
  o1 = slice(1, k, a);
  o2 = slice(2, k, a);
  o3 = slice(3, k, a);
  o4 = slice(4, k, a);
  o5 = slice(5, k, a);
  o6 = slice(6, k, a);
  o7 = slice(7, k, a);
}

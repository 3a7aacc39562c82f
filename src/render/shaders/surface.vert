// Strip and cluster surfaces: refined vertices (positions, tangents along the skeleton)
// as six float streams, the piece and texture coordinates per vertex.
layout(location = 0) in float px;
layout(location = 1) in float py;
layout(location = 2) in float pz;
layout(location = 3) in float tx;
layout(location = 4) in float ty;
layout(location = 5) in float tz;
layout(location = 6) in uint piece;
layout(location = 7) in vec2 uv;  // u root → tip, v across / around

out SurfaceData {
  vec3 world;
  vec3 tangent;
  vec2 uv;
  flat uint piece;
} v;

void main() {
  vec3 p = vec3(px, py, pz);
  v.world = p;
  v.tangent = vec3(tx, ty, tz);
  v.uv = uv;
  v.piece = piece;
#ifdef SHADOW_PASS
  gl_Position = light_view_proj * vec4(p, 1.0);
#else
  gl_Position = view_proj * vec4(p, 1.0);
#endif
}

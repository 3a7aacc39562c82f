in VertexData {
  vec3 world;
  vec3 tangent;
  vec3 color;
  flat uint curve;
} v;

layout(location = 0) out vec4 color;

void main() {
  Curve c = curves[v.curve];
  vec3 T = normalize(v.tangent);
  vec3 V = normalize(camera_pos.xyz - v.world);
  // a strand has no surface normal: the one facing the viewer across the strand
  vec3 N = normalize(V - dot(V, T) * T + vec3(1e-6));
  vec3 base = v.color;
  if (misc.x > 0.5) base = mix(base, overlayColor(c.flags & 3u), 0.75);
  vec3 lit = shadeHair(v.world, T, N, base, transmittance(v.world));
  int mask = coverageMask(c.alpha * misc.y, (c.flags & 4u) != 0u, float(v.curve & 63u));
  if (mask == 0) discard;
  gl_SampleMask[0] = mask;
  color = encodeOutput(lit);
}

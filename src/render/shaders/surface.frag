in SurfaceData {
  vec3 world;
  vec3 tangent;
  vec2 uv;
  flat uint piece;
} v;

layout(location = 0) out vec4 color;

void main() {
  Piece p = pieces[v.piece];
  // the texture shows strands along u; across, it repeats once per texture_scale
  vec4 tex = texture(strand_texture, vec2(v.uv.y * p.texture_scale, v.uv.x));
  vec3 T = normalize(v.tangent);
  vec3 V = normalize(camera_pos.xyz - v.world);
  vec3 Ng = normalize(cross(dFdx(v.world), dFdy(v.world)));
  if (dot(Ng, V) < 0.0) Ng = -Ng;
  // Kajiya–Kay needs only the tangent; the shift and the volume term use the normal
  // across the strands facing the viewer, as for strands
  vec3 N = normalize(V - dot(V, T) * T + vec3(1e-6));
  N = normalize(mix(N, Ng, 0.5));
  vec3 base = mix(root_color.rgb, tip_color.rgb, v.uv.x) * tex.rgb * 2.0;
  if (misc.x > 0.5) base = mix(base, overlayColor(p.flags & 3u), 0.75);
  vec3 lit = shadeHair(v.world, T, N, base, transmittance(v.world));
  int mask = coverageMask(p.alpha * tex.a, (p.flags & 4u) != 0u, float(v.piece & 63u) + 0.5);
  if (mask == 0) discard;
  gl_SampleMask[0] = mask;
  color = encodeOutput(lit);
}

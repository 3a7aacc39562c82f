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

layout(location = 0) out vec4 color;

void main() {
  // the texture shows strands along u; across, it repeats once per texture_scale
  vec4 tex = texture(strand_texture, vec2(v.uv.y * v.info.y, v.uv.x));
  // a tube's far wall is culled: its near wall covers for both, 1 − (1 − a)²
  float a = tex.a;
  if (((v.bits >> 7) & 3u) == 1u) a *= 2.0 - a;
  int mask = coverageMask(v.info.x * a, (v.bits & 64u) != 0u, float(v.bits & 63u) + 0.5);
  if (mask == 0) discard;
  gl_SampleMask[0] = mask;
  // the volume term on the normal halfway between the geometric one and the view-facing
  // one across the strands (which faces the viewer)
  vec3 Ng = normalize(cross(dFdx(v.world), dFdy(v.world)));
  if (dot(Ng, v.normal) < 0.0) Ng = -Ng;
  vec3 N = normalize(v.normal + Ng);
  vec3 base = mix(root_color.rgb, tip_color.rgb, v.uv.x) * tex.rgb * 2.0;
  if (misc.x > 0.5) base = mix(base, overlayColor((v.bits >> 7) & 3u), 0.75);
  vec3 lit = base * (v.ambient + v.key_diffuse * volumeTerm(N, key_dir.xyz) +
                     v.fill_diffuse * volumeTerm(N, fill_dir.xyz)) +
             v.highlight;
  color = encodeOutput(lit);
}

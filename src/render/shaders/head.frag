in HeadData {
  vec3 world;
  vec3 normal;
} v;

layout(location = 0) out vec4 color;

void main() {
  vec3 N = normalize(v.normal);
  vec3 V = normalize(camera_pos.xyz - v.world);
  if (dot(N, V) < 0.0) N = -N;
  vec3 base = head_color.rgb;
  // skin: wrapped Lambert (light bleeds a little past the terminator) and a weak sheen
  float wrap = 0.25;
  float dk = max((dot(N, key_dir.xyz) + wrap) / (1.0 + wrap), 0.0);
  float df = max((dot(N, fill_dir.xyz) + wrap) / (1.0 + wrap), 0.0);
  vec3 H = normalize(key_dir.xyz + V);
  float sk = 0.08 * pow(max(dot(N, H), 0.0), 24.0);
  // hair shadows fall on the head (the head's own opacity is behind its surface)
  float t = transmittance(v.world + N * 0.004);
  vec3 c = base * root_color.w + t * key_color.rgb * (base * dk + sk) + fill_color.rgb * base * df;
  color = encodeOutput(c);
}

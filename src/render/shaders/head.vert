layout(location = 0) in vec3 position;  // head frame
layout(location = 1) in vec3 normal;

out HeadData {
  vec3 world;
  vec3 normal;
} v;

void main() {
  vec4 w = head_model * vec4(position, 1.0);
  v.world = w.xyz;
  v.normal = mat3(head_model) * normal;
#ifdef SHADOW_PASS
  gl_Position = light_view_proj * w;
#else
  gl_Position = view_proj * w;
#endif
}

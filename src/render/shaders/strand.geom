// Strands wider than a pixel: each segment becomes a camera-facing ribbon of
// view.z pixels, expanded in screen space across the segment's projected direction.
layout(lines) in;
layout(triangle_strip, max_vertices = 4) out;

in VertexData {
  vec3 color;
  flat float alpha;
  flat uint bits;
} vin[];

out VertexData {
  vec3 color;
  flat float alpha;
  flat uint bits;
} vout;

void main() {
  vec4 a = gl_in[0].gl_Position, b = gl_in[1].gl_Position;
  if (a.w <= 0.0 || b.w <= 0.0) return;
  vec2 sa = a.xy / a.w * view.xy, sb = b.xy / b.w * view.xy;
  vec2 d = sb - sa;
  float l = length(d);
  vec2 n = l > 1e-6 ? vec2(-d.y, d.x) / l : vec2(1.0, 0.0);
  vec2 off = n * view.z / view.xy;  // half width in NDC (view.z pixels total)
  for (int k = 0; k < 4; ++k) {
    int e = k / 2;
    vec4 p = e == 0 ? a : b;
    float side = (k % 2 == 0) ? -1.0 : 1.0;
    gl_Position = p + vec4(off * side * p.w, 0.0, 0.0);
    vout.color = vin[e].color;
    vout.alpha = vin[e].alpha;
    vout.bits = vin[e].bits;
    EmitVertex();
  }
  EndPrimitive();
}

in VertexData {
  vec3 world;
  vec3 tangent;
  vec3 color;  // shaded in the vertex shader
  flat uint curve;
} v;

layout(location = 0) out vec4 color;

void main() {
  Curve c = curves[v.curve];
  int mask = coverageMask(c.alpha * misc.y, (c.flags & 4u) != 0u, float(v.curve & 63u));
  if (mask == 0) discard;
  gl_SampleMask[0] = mask;
  color = encodeOutput(v.color);
}

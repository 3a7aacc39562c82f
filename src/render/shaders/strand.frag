// STRAND_OPAQUE: curves that cover every sample (not fading, a pixel wide or wider) only
// write their colour (no sample mask, no discard: the cheapest fragment llvmpipe runs);
// the others get their coverage as an MSAA sample mask
in VertexData {
  vec3 color;  // shaded and gamma-encoded in the vertex shader
  flat float alpha;
  flat uint bits;
} v;

layout(location = 0) out vec4 color;

void main() {
#ifndef STRAND_OPAQUE
  int mask = coverageMask(v.alpha, (v.bits & 64u) != 0u, float(v.bits & 63u));
  if (mask == 0) discard;
  gl_SampleMask[0] = mask;
#endif
  color = vec4(v.color, 1.0);
}

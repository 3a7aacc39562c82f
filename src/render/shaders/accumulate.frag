// motion blur: one resolved sub-frame added with weight 1/subframes
in vec2 uv;
layout(binding = 2) uniform sampler2D subframe;
layout(location = 0) out vec4 color;

void main() {
  color = texture(subframe, uv) * misc.z;
}

#version 430

// Straight (not premultiplied) alpha; blending, when wanted, is set up in GL.
layout(binding = UNIT_OVERLAY) uniform sampler2D u_image;
in vec2 v_uv;
out vec4 f_color;

void main() {
    f_color = texture(u_image, v_uv);
}

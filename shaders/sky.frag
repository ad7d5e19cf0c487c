#version 450

layout(binding = UNIT_SKY) uniform samplerCube u_sky;
in vec3 v_dir;  // from sky.vert: the view's direction through this pixel
out vec4 f_color;

void main() {
    f_color = vec4(texture(u_sky, v_dir).rgb, 1.0);
}

// Forward lighting: ambient + per-light Lambert diffuse + Blinn-Phong specular.
// With specular 0 and one directional light this is exactly the bench room's
// albedo * (ambient + intensity * max(0, N.L)).
#define MAX_LIGHTS 16
uniform float u_ambient;
uniform int u_light_count;
uniform vec4 u_light_vec[MAX_LIGHTS];  // xyz: toward the light (w=0) or position (w=1)
uniform vec4 u_light_col[MAX_LIGHTS];  // rgb * intensity, range

vec3 shade(vec3 albedo, vec3 n, vec3 p, vec3 eye, float specular, float shininess) {
    vec3 color = albedo * u_ambient;
    vec3 to_eye = normalize(eye - p);
    for (int i = 0; i < u_light_count; ++i) {
        vec3 l = u_light_vec[i].xyz;
        float att = 1.0;
        if (u_light_vec[i].w > 0.5) {
            vec3 d = l - p;
            float dist = length(d);
            l = d / max(dist, 1e-4);
            float f = clamp(1.0 - dist / u_light_col[i].w, 0.0, 1.0);
            att = f * f;
        }
        float ndl = max(dot(n, l), 0.0);
        color += albedo * u_light_col[i].rgb * (ndl * att);
        if (specular > 0.0 && ndl > 0.0) {
            vec3 h = normalize(l + to_eye);
            color += u_light_col[i].rgb * (specular * att * pow(max(dot(n, h), 0.0), shininess));
        }
    }
    return color;
}

// Parallax correction against an oriented box (an AABB has identity axes).
// The ray p + t*d is taken into the box's frame, intersected with the slabs
// from inside, and the hit point brought back out; the cube is then sampled
// along hit - capture point. Mirrors engine/parallax.py (tested against it).
vec3 parallax_direction(vec3 p, vec3 d, vec3 capture, vec3 center, vec3 half_size,
                        vec3 ax, vec3 ay, vec3 az) {
    mat3 to_world = mat3(ax, ay, az);
    mat3 to_box = transpose(to_world);
    vec3 lp = to_box * (p - center);
    vec3 ld = to_box * d;
    // Points slightly outside still find the far wall; zero components give
    // +inf (never the minimum), not NaN.
    vec3 safe = vec3(abs(ld.x) > 1e-8 ? ld.x : 1e-8, abs(ld.y) > 1e-8 ? ld.y : 1e-8,
                     abs(ld.z) > 1e-8 ? ld.z : 1e-8);
    vec3 t_far = max((half_size - lp) / safe, (-half_size - lp) / safe);
    float t = max(min(min(t_far.x, t_far.y), t_far.z), 0.0);
    vec3 hit = center + to_world * (lp + ld * t);
    vec3 dir = hit - capture;
    return dot(dir, dir) > 1e-12 ? dir : d;
}

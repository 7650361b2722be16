/* Blinn-Phong with a head light (light, view and half vector all point to the eye),
 * two-sided, for the iso-surface and for gradient-shaded DVR. */

/* The unit normal facing the eye: outward is -gradient (values above the iso-value are
 * inside); a zero gradient faces the eye. */
inline float3 bcl_normal(float3 g, float3 dir) {
    float len = length(g);
    return len > 0.0f ? -g / len : -dir;
}

/* `rgb` lit from the eye with material (ambient, diffuse, specular, shininess). */
inline float3 bcl_blinn_phong(float3 n, float3 dir, float3 rgb, float4 material) {
    if (dot(n, dir) > 0.0f) n = -n;          /* two-sided */
    float3 l = -dir;
    float diffuse = fmax(dot(n, l), 0.0f);
    float specular = pow(diffuse, material.w);
    return rgb * (material.x + material.y * diffuse) + material.z * specular;
}

/* Skeleton: first-hit iso-surface ray casting, one work-item per pixel; the reconstruction is
 * BCL_FILTER (or, with BCL_SIGNAL, the analytic signal), everything else is shared.
 * Camera, volume placement and shading arrive in one __constant bcl_view, whose typedef the
 * host generates from its dtype (bcl/kernels/structs.py: VIEW_FIELDS names each field). */
#ifdef __clang__
#pragma clang attribute pop   /* pushed in common.h: the helpers are inlined, not the kernel */
#endif

#ifdef BCL_SIGNAL
#define BCL_VALUE(p) bcl_signal(p)
#else
#define BCL_VALUE(p) BCL_FILTER(BCL_VOLUME_ARGS, ((p) - view->origin.xyz) * view->inv_spacing.xyz)
#endif

__kernel void bcl_render(BCL_VOLUME_TYPE vol, int4 dims, __constant bcl_view *view,
                         __global float4 *restrict rgba, __global float *restrict depth) {
    int col = get_global_id(0), row = get_global_id(1);
    int width = (int)view->image.x, height = (int)view->image.y;
    if (col >= width || row >= height) return;
    size_t pixel = (size_t)row * width + col;
#ifdef BCL_COUNT_FETCHES
    int count = 0;
    int *bcl_nfetch = &count;
#endif

    /* The camera convention of bcl.Camera. */
    float tan_half = view->image.z;
    float x = (2.0f * (col + 0.5f) / width - 1.0f) * tan_half * view->image.w;
    float y = (1.0f - 2.0f * (row + 0.5f) / height) * tan_half;
    float3 eye = view->eye.xyz;
    float3 dir = normalize(view->forward.xyz + x * view->right.xyz + y * view->up.xyz);

    /* Clip the ray to the box (slabs); the eye may be inside. */
    float3 inv = 1.0f / dir;
    float3 ta = (view->box_lo.xyz - eye) * inv, tb = (view->box_hi.xyz - eye) * inv;
    float3 tnear = fmin(ta, tb), tfar = fmax(ta, tb);
    float t0 = fmax(fmax(tnear.x, tnear.y), fmax(tnear.z, 0.0f));
    float t1 = fmin(fmin(tfar.x, tfar.y), tfar.z);

    float iso = view->march.x, step = view->march.y;
    int refine_steps = (int)view->march.w;
    bool hit = false, cap = false;
    float t_hit = INFINITY;
    if (t0 <= t1) {
        float v0 = BCL_VALUE(eye + t0 * dir);
        if (v0 >= iso) {            /* already inside at the entry point: the box closes it */
            hit = cap = true;
            t_hit = t0;
        } else {
            float tp = t0, vp = v0;
            int n = (int)ceil((t1 - t0) / step);
            for (int k = 1; k <= n; ++k) {
                float t = k == n ? t1 : t0 + k * step;
                float v = BCL_VALUE(eye + t * dir);
                if (v >= iso && !hit) {
                    hit = true;
                    float lo = tp, hi = t, vlo = vp, vhi = v;
                    for (int i = 0; i < refine_steps; ++i) {   /* bisection */
                        float mid = 0.5f * (lo + hi);
                        float vm = BCL_VALUE(eye + mid * dir);
                        if (vm >= iso) { hi = mid; vhi = vm; } else { lo = mid; vlo = vm; }
                    }
                    t_hit = refine_steps > 0
                        ? lo + (hi - lo) * clamp((iso - vlo) / (vhi - vlo), 0.0f, 1.0f) : hi;
#ifndef BCL_NO_EARLY_EXIT
                    break;
#endif
                }
                tp = t;
                vp = v;
            }
        }
    }

    float4 color = (float4)(0.0f);
    if (hit) {
        float3 p = eye + t_hit * dir;
        float3 n;
        if (cap && t0 > 0.0f) {      /* the face of the box the ray entered through */
            float3 face = (float3)(tnear.x == t0, tnear.y == t0, tnear.z == t0);
            n = -sign(dir) * face;
        } else {
#ifdef BCL_SIGNAL
            float3 g = bcl_signal_gradient(p);
#else
            float d = view->march.z;  /* central differences through the same filter */
            float3 g = (float3)(BCL_VALUE(p + (float3)(d, 0.0f, 0.0f)) - BCL_VALUE(p - (float3)(d, 0.0f, 0.0f)),
                                BCL_VALUE(p + (float3)(0.0f, d, 0.0f)) - BCL_VALUE(p - (float3)(0.0f, d, 0.0f)),
                                BCL_VALUE(p + (float3)(0.0f, 0.0f, d)) - BCL_VALUE(p - (float3)(0.0f, 0.0f, d)));
#endif
            float len = length(g);
            n = len > 0.0f ? -g / len : -dir;   /* values >= iso are inside: outward is -grad */
        }
        if (dot(n, dir) > 0.0f) n = -n;          /* two-sided */
        /* Blinn-Phong with a head light: light, view and half vector all point to the eye. */
        float3 l = -dir;
        float diffuse = fmax(dot(n, l), 0.0f);
        float specular = pow(diffuse, view->material.w);
        float3 rgb = view->color.xyz * (view->material.x + view->material.y * diffuse) +
                     view->material.z * specular;
        color = (float4)(clamp(rgb, 0.0f, 1.0f), 1.0f);
    }
    rgba[pixel] = color;
    depth[pixel] = t_hit;
}

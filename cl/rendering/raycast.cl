/* Skeleton: first-hit iso-surface ray casting; the reconstruction is BCL_FILTER (or, with
 * BCL_SIGNAL, the analytic signal), everything else is shared. Camera, volume placement and
 * shading arrive in one __constant bcl_view, whose typedef the host generates from its dtype
 * (bcl/kernels/structs.py: VIEW_FIELDS names each field).
 *
 * Each work-item casts BCL_RAYS rays, consecutive pixels in row-major order: the SIMD width
 * where these loops vectorize (buffer storage on PoCL's CPU devices), else one. The work is
 * split into phases, each a loop over the rays that CPU compilers vectorize (common.h), rays
 * in lanes: set-up and entry value, the march (all rays' step k before step k + 1, each ray
 * stopping at its own exit or, with early termination, its first hit), the bracket and
 * bisection, the gradient, and shading (scalar). Per ray it computes exactly what one ray
 * per work-item would: the same positions, values, hit and refinement. A lane with nothing
 * to do computes on (clamped, harmless) positions and
 * its result is discarded. */
#ifdef __clang__
#pragma clang attribute pop   /* pushed in common.h: the helpers are inlined, not the kernel */
#endif

#ifndef BCL_RAYS   /* rays per work-item, set by the host (bcl.Renderer.rays) */
#define BCL_RAYS 1
#endif

/* The value at world (x, y, z). */
#ifdef BCL_SIGNAL
#define BCL_VALUE(X, Y, Z) bcl_signal((float3)(X, Y, Z))
#else
#define BCL_VALUE(X, Y, Z) BCL_FILTER(BCL_VOLUME_ARGS, (float3)(                          \
    bcl_clamp_position(((X) - view->origin.x) * view->inv_spacing.x),                  \
    bcl_clamp_position(((Y) - view->origin.y) * view->inv_spacing.y),                  \
    bcl_clamp_position(((Z) - view->origin.z) * view->inv_spacing.z)))
#endif

/* The ray through pixel `pixel` (the camera convention of bcl.Camera): its unit direction and
 * its entry and exit distances t0 <= t1 through the box (slabs; the eye may be inside), and
 * the distances to the three entry planes (for the normal of a capped surface). */
inline void bcl_ray(__constant bcl_view *view, int pixel, float *dx, float *dy, float *dz,
                    float *t0, float *t1, float *nx, float *ny, float *nz) {
    int width = (int)view->image.x, height = (int)view->image.y;
    int col = pixel % width, row = pixel / width;
    float tan_half = view->image.z;
    float x = (2.0f * (col + 0.5f) / width - 1.0f) * tan_half * view->image.w;
    float y = (1.0f - 2.0f * (row + 0.5f) / height) * tan_half;
    float fx = view->forward.x + x * view->right.x + y * view->up.x;
    float fy = view->forward.y + x * view->right.y + y * view->up.y;
    float fz = view->forward.z + x * view->right.z + y * view->up.z;
    float len = sqrt(fx * fx + fy * fy + fz * fz);
    *dx = fx / len;
    *dy = fy / len;
    *dz = fz / len;
    float ix = 1.0f / *dx, iy = 1.0f / *dy, iz = 1.0f / *dz;
    float ax = (view->box_lo.x - view->eye.x) * ix, bx = (view->box_hi.x - view->eye.x) * ix;
    float ay = (view->box_lo.y - view->eye.y) * iy, by = (view->box_hi.y - view->eye.y) * iy;
    float az = (view->box_lo.z - view->eye.z) * iz, bz = (view->box_hi.z - view->eye.z) * iz;
    *nx = fmin(ax, bx);
    *ny = fmin(ay, by);
    *nz = fmin(az, bz);
    *t0 = fmax(fmax(*nx, *ny), fmax(*nz, 0.0f));
    *t1 = fmin(fmin(fmax(ax, bx), fmax(ay, by)), fmax(az, bz));
}

__kernel void bcl_render(BCL_VOLUME_TYPE vol, int4 dims, __constant bcl_view *view,
                         __global float4 *restrict rgba, __global float *restrict depth) {
    int pixels = (int)view->image.x * (int)view->image.y;
    int first = get_global_id(0) * BCL_RAYS;
    if (first >= pixels) return;
#ifdef BCL_COUNT_FETCHES
    int count = 0;
    int *bcl_nfetch = &count;
#endif
    float ex = view->eye.x, ey = view->eye.y, ez = view->eye.z;
    float iso = view->march.x, step = view->march.y;
    int refine_steps = (int)view->march.w;

    /* Per ray: direction, entry/exit, steps (all, and left: 0 when done), hit / capped, the
     * step at the first crossing of iso, then that crossing's bracket (lo, hi, vlo, vhi). */
    float dxs[BCL_RAYS], dys[BCL_RAYS], dzs[BCL_RAYS], t0s[BCL_RAYS], t1s[BCL_RAYS];
    float los[BCL_RAYS], his[BCL_RAYS], vlos[BCL_RAYS], vhis[BCL_RAYS];
    float thits[BCL_RAYS], gxs[BCL_RAYS], gys[BCL_RAYS], gzs[BCL_RAYS];
    int steps[BCL_RAYS], ns[BCL_RAYS], hits[BCL_RAYS], caps[BCL_RAYS], khs[BCL_RAYS];

    /* Set-up: the ray, and the value where it enters; inside already there: the box caps it.
     * A packet whose rays all miss the box (or hit nothing) skips the phases it needs not. */
    int live = 0;
    BCL_VECTORIZE
    for (int l = 0; l < BCL_RAYS; ++l) {
        float dx, dy, dz, t0, t1, nx, ny, nz;
        bcl_ray(view, min(first + l, pixels - 1), &dx, &dy, &dz, &t0, &t1, &nx, &ny, &nz);
        dxs[l] = dx; dys[l] = dy; dzs[l] = dz; t0s[l] = t0; t1s[l] = t1;
        steps[l] = 0; ns[l] = 0; hits[l] = 0; caps[l] = 0; khs[l] = 0; thits[l] = INFINITY;
        live |= t0 <= t1;
    }
    int most = 0;
    if (live) {
        BCL_VECTORIZE
        for (int l = 0; l < BCL_RAYS; ++l) {
            float t0 = t0s[l], t1 = t1s[l];
            float v0 = BCL_VALUE(ex + t0 * dxs[l], ey + t0 * dys[l], ez + t0 * dzs[l]);
            int inside = t0 <= t1;
            int cap = inside & (v0 >= iso);
            int n = convert_int(ceil((inside & !cap) ? (t1 - t0) / step : 0.0f));
            steps[l] = n; ns[l] = n; hits[l] = cap; caps[l] = cap;
            most = max(most, n);
        }
    }

    /* March: step k of every ray, at t0 + k step (the last one at t1); remember the first
     * step whose value reaches iso. (Only step numbers are kept: the bracket's values are
     * recomputed below at the same positions, so they are the same values. Keeping them here
     * made the compiler pick between two arrays' addresses, which the vectorizer refuses.) */
    for (int k = 1; k <= most; ++k) {
        int more = 0;
        BCL_VECTORIZE
        for (int l = 0; l < BCL_RAYS; ++l) {
            int n = ns[l];
            float t = k == steps[l] ? t1s[l] : t0s[l] + k * step;
            float v = BCL_VALUE(ex + t * dxs[l], ey + t * dys[l], ez + t * dzs[l]);
            int cross = (k <= n) & (v >= iso) & !hits[l];
            hits[l] |= cross;
            khs[l] = cross ? k : khs[l];
#ifndef BCL_NO_EARLY_EXIT
            n = cross ? 0 : n;
            ns[l] = n;
#endif
            more |= k < n;
        }
        if (!more)
            break;
    }

    int any = 0;
    for (int l = 0; l < BCL_RAYS; ++l)
        any |= hits[l];
    if (any) {
        /* The bracket of each first crossing: the samples before and at it. (Loops with one
         * value each from here on: with two cubic filters' worth of loads and a few stores in
         * one loop, LLVM's dependence analysis gives up and the loop stays scalar.) */
        BCL_VECTORIZE
        for (int l = 0; l < BCL_RAYS; ++l) {
            int k = khs[l];
            float lo = k <= 1 ? t0s[l] : t0s[l] + (k - 1) * step;
            los[l] = lo;
            vlos[l] = BCL_VALUE(ex + lo * dxs[l], ey + lo * dys[l], ez + lo * dzs[l]);
        }
        BCL_VECTORIZE
        for (int l = 0; l < BCL_RAYS; ++l) {
            int k = khs[l];
            float hi = k == steps[l] ? t1s[l] : t0s[l] + k * step;
            his[l] = hi;
            vhis[l] = BCL_VALUE(ex + hi * dxs[l], ey + hi * dys[l], ez + hi * dzs[l]);
        }

        /* Bisection of each bracket. */
        for (int i = 0; i < refine_steps; ++i) {
            BCL_VECTORIZE
            for (int l = 0; l < BCL_RAYS; ++l) {
                float lo = los[l], hi = his[l];
                float mid = 0.5f * (lo + hi);
                float vm = BCL_VALUE(ex + mid * dxs[l], ey + mid * dys[l], ez + mid * dzs[l]);
                int up = vm >= iso;
                his[l] = up ? mid : hi;
                vhis[l] = up ? vm : vhis[l];
                los[l] = up ? lo : mid;
                vlos[l] = up ? vlos[l] : vm;
            }
        }

        /* The hit distance, and the gradient there: central differences through the same
         * filter (one axis per loop), or the analytic gradient. */
        BCL_VECTORIZE
        for (int l = 0; l < BCL_RAYS; ++l) {
            float lo = los[l], hi = his[l], vlo = vlos[l], vhi = vhis[l];
            float t = caps[l] ? t0s[l]
                    : refine_steps > 0 ? lo + (hi - lo) * clamp((iso - vlo) / (vhi - vlo), 0.0f, 1.0f)
                    : hi;
            thits[l] = hits[l] ? t : INFINITY;
            los[l] = hits[l] ? t : t0s[l];   /* where to take the gradient: finite on misses */
        }
#ifdef BCL_SIGNAL
        for (int l = 0; l < BCL_RAYS; ++l) {
            float t = los[l];
            float3 g = bcl_signal_gradient((float3)(ex + t * dxs[l], ey + t * dys[l], ez + t * dzs[l]));
            gxs[l] = g.x; gys[l] = g.y; gzs[l] = g.z;
        }
#else
        /* g = value(p + d e_i) - value(p - d e_i) per axis, one value per loop. */
#define BCL_GRADIENT_TERM(G, OP, SX, SY, SZ)                                              \
        BCL_VECTORIZE                                                                     \
        for (int l = 0; l < BCL_RAYS; ++l) {                                             \
            float t = los[l];                                                             \
            float v = BCL_VALUE(ex + t * dxs[l] + (SX), ey + t * dys[l] + (SY),           \
                                ez + t * dzs[l] + (SZ));                                  \
            G[l] = G[l] OP v;                                                             \
        }
        float d = view->march.z;
        for (int l = 0; l < BCL_RAYS; ++l)
            gxs[l] = gys[l] = gzs[l] = 0.0f;
        BCL_GRADIENT_TERM(gxs, +, d, 0.0f, 0.0f)
        BCL_GRADIENT_TERM(gxs, -, -d, 0.0f, 0.0f)
        BCL_GRADIENT_TERM(gys, +, 0.0f, d, 0.0f)
        BCL_GRADIENT_TERM(gys, -, 0.0f, -d, 0.0f)
        BCL_GRADIENT_TERM(gzs, +, 0.0f, 0.0f, d)
        BCL_GRADIENT_TERM(gzs, -, 0.0f, 0.0f, -d)
#endif
    }

    /* Shading, one pixel at a time. */
    for (int l = 0; l < BCL_RAYS && first + l < pixels; ++l) {
        float4 color = (float4)(0.0f);
        if (hits[l]) {
            float3 dir = (float3)(dxs[l], dys[l], dzs[l]);
            float3 n;
            float t0 = t0s[l];
            if (caps[l] && t0 > 0.0f) {   /* the face of the box the ray entered through */
                float dx, dy, dz, t0_, t1, nx, ny, nz;
                bcl_ray(view, first + l, &dx, &dy, &dz, &t0_, &t1, &nx, &ny, &nz);
                float3 face = (float3)(nx == t0, ny == t0, nz == t0);
                n = -sign(dir) * face;
            } else {
                float3 g = (float3)(gxs[l], gys[l], gzs[l]);
                float len = length(g);
                n = len > 0.0f ? -g / len : -dir;   /* values >= iso are inside: outward is -grad */
            }
            if (dot(n, dir) > 0.0f) n = -n;          /* two-sided */
            /* Blinn-Phong with a head light: light, view and half vector all point to the eye. */
            float3 light = -dir;
            float diffuse = fmax(dot(n, light), 0.0f);
            float specular = pow(diffuse, view->material.w);
            float3 rgb = view->color.xyz * (view->material.x + view->material.y * diffuse) +
                         view->material.z * specular;
            color = (float4)(clamp(rgb, 0.0f, 1.0f), 1.0f);
        }
        rgba[first + l] = color;
        depth[first + l] = thits[l];
    }
}

/* The CPU ceiling for bcl's filters: the same math as cl/filters/ *.cl over the buffer storage
 * (cl/storage_buffer.h), written as plain C over float arrays so that gcc/clang can vectorize it
 * (OpenMP threads over points, `omp simd` within a thread, AVX gathers for the fetches). It is
 * the yardstick for bench_sample: what a straightforward native implementation reaches on the
 * same CPU, with no OpenCL runtime in between.
 *
 * Layout: vol holds planes [a, b] (just [a] for cc_trilinear), each [z][y][x] of nx*ny*nz
 * floats; points are (x, y, z) world positions; r = (p - origin) * inv_h is in a-index units
 * (a[k][j][i] at (i, j, k), b[k][j][i] at (i, j, k) + 1/2). Borders clamp to edge per texel
 * index, exactly as bcl_texel / bcl_trilinear do. Indices are int (one plane < 2^31 floats).
 *
 * Everything is branch-free (selects, not ifs). It calls neither roundf nor floorf: without
 * -ffast-math (strictly, with -ftrapping-math) gcc 12 vectorizes neither, and one scalar call
 * keeps the whole loop scalar. floor is done by integer truncation instead (exact here, since
 * |r| <= 2^20), which vectorizes under any flags. */
#include <math.h>
#ifdef _OPENMP
#include <omp.h>
#endif

typedef struct { int nx, ny, nz; } grid;

static inline float lerp(float a, float b, float t) { return a + (b - a) * t; } /* OpenCL mix */
static inline int clampi(int i, int hi) { i = i < 0 ? 0 : i; return i > hi ? hi : i; }
static inline int mini0(int i) { return i < 0 ? i : 0; }
static inline float maxf(float a, float b) { return a > b ? a : b; }
static inline float minf(float a, float b) { return a < b ? a : b; }
/* Exact floor for |x| < 2^31: truncate, then step down where truncation went up. */
static inline float floor_(float x) { float t = (float)(int)x; return t - (t > x ? 1.0f : 0.0f); }

/* bcl_div: a / b, or 0 where b == 0 (there a == 0 too). The divisor is made nonzero first so
 * no lane ever divides by zero (that would stop gcc from if-converting under -ftrapping-math). */
static inline float safe_div(float a, float b) {
    float q = a / (b != 0.0f ? b : 1.0f);
    return b != 0.0f ? q : 0.0f;
}

static inline float texel(const float *p, grid g, int i, int j, int k) {
    return p[(clampi(k, g.nz - 1) * g.ny + clampi(j, g.ny - 1)) * g.nx + clampi(i, g.nx - 1)];
}

/* bcl_trilinear: trilinear interpolation at (x, y, z) in the plane's own index units. */
static inline float trilinear(const float *p, grid g, float x, float y, float z) {
    float fx = floor_(x), fy = floor_(y), fz = floor_(z);
    float tx = x - fx, ty = y - fy, tz = z - fz;
    int ix = (int)fx, iy = (int)fy, iz = (int)fz;
    int x0 = clampi(ix, g.nx - 1), x1 = clampi(ix + 1, g.nx - 1);
    int y0 = clampi(iy, g.ny - 1) * g.nx, y1 = clampi(iy + 1, g.ny - 1) * g.nx;
    int z0 = clampi(iz, g.nz - 1) * g.nx * g.ny, z1 = clampi(iz + 1, g.nz - 1) * g.nx * g.ny;
    float c00 = lerp(p[z0 + y0 + x0], p[z0 + y0 + x1], tx);
    float c10 = lerp(p[z0 + y1 + x0], p[z0 + y1 + x1], tx);
    float c01 = lerp(p[z1 + y0 + x0], p[z1 + y0 + x1], tx);
    float c11 = lerp(p[z1 + y1 + x0], p[z1 + y1 + x1], tx);
    return lerp(lerp(c00, c10, ty), lerp(c01, c11, ty), tz);
}

/* bcl_edge: linear fetch at i + t * step on the edge from i to i + step. */
static inline float edge(const float *p, grid g, int i, int j, int k, int si, int sj, int sk,
                         float t) {
    return lerp(texel(p, g, i, j, k), texel(p, g, i + si, j + sj, k + sk), t);
}

/* bcl_tetrahedron_at. base = round(r) half up, done as floor plus a correction so that
 * d = r - base is exact and lies in [-1/2, 1/2) (floor(r + 0.5f) rounds r + 0.5f first).
 * Ties to OpenCL's round (half away from zero) differ only at d = -1/2, where the box spline
 * is continuous. e1 / e3 are the indicator vectors of p1 / p3 (same tie rules as common.h). */
typedef struct { int bx, by, bz, sx, sy, sz, e1x, e1y, e1z, e3x, e3y, e3z; float x, y, z; } tet;

static inline float round_half_up(float r, float *d) {
    float f = floor_(r), t = r - f;
    float up = t >= 0.5f ? 1.0f : 0.0f;
    *d = t - up;
    return f + up;
}

static inline tet tet_at(float rx, float ry, float rz) {
    tet t;
    float dx, dy, dz;
    t.bx = (int)round_half_up(rx, &dx);
    t.by = (int)round_half_up(ry, &dy);
    t.bz = (int)round_half_up(rz, &dz);
    float ax = fabsf(dx), ay = fabsf(dy), az = fabsf(dz);
    t.sx = dx < 0.0f ? -1 : 1;
    t.sy = dy < 0.0f ? -1 : 1;
    t.sz = dz < 0.0f ? -1 : 1;
    t.e1x = (ax >= ay) & (ax >= az);
    t.e1y = !t.e1x & (ay >= az);
    t.e1z = !t.e1x & !t.e1y;
    t.e3z = (az <= ay) & (az <= ax);
    t.e3y = !t.e3z & (ay <= ax);
    t.e3x = !t.e3z & !t.e3y;
    t.x = maxf(ax, maxf(ay, az));
    t.z = minf(ax, minf(ay, az));
    t.y = maxf(minf(ax, ay), minf(maxf(ax, ay), az)); /* median, exact */
    return t;
}

/* Box spline, 4 nearest fetches with barycentric weights (box_nearest.cl). */
static inline float f_box_nearest(const float *pa, const float *pb, grid g,
                                  float rx, float ry, float rz) {
    tet t = tet_at(rx, ry, rz);
    int r4x = t.bx + mini0(t.sx), r4y = t.by + mini0(t.sy), r4z = t.bz + mini0(t.sz);
    return (1.0f - t.x - t.y) * texel(pa, g, t.bx, t.by, t.bz)
         + (t.x - t.y) * texel(pa, g, t.bx + t.sx * t.e1x, t.by + t.sy * t.e1y, t.bz + t.sz * t.e1z)
         + (t.y - t.z) * texel(pb, g, r4x - t.sx * t.e3x, r4y - t.sy * t.e3y, r4z - t.sz * t.e3z)
         + (t.y + t.z) * texel(pb, g, r4x, r4y, r4z);
}

/* Box spline, 2 edge fetches (box_linear.cl, the paper's Eq. 19). */
static inline float f_box_linear(const float *pa, const float *pb, grid g,
                                 float rx, float ry, float rz) {
    tet t = tet_at(rx, ry, rz);
    float two_y = 2.0f * t.y;
    float fa = edge(pa, g, t.bx, t.by, t.bz, t.sx * t.e1x, t.sy * t.e1y, t.sz * t.e1z,
                    safe_div(t.x - t.y, 1.0f - two_y));
    float fb = edge(pb, g, t.bx + mini0(t.sx), t.by + mini0(t.sy), t.bz + mini0(t.sz),
                    -t.sx * t.e3x, -t.sy * t.e3y, -t.sz * t.e3z, safe_div(t.y - t.z, two_y));
    return lerp(fa, fb, two_y);
}

/* BCC trilinear B-spline: mean of one trilinear fetch per sub-lattice (bspline_linear.cl). */
static inline float f_bspline_linear(const float *pa, const float *pb, grid g,
                                     float rx, float ry, float rz) {
    return 0.5f * (trilinear(pa, g, rx, ry, rz)
                   + trilinear(pb, g, rx - 0.5f, ry - 0.5f, rz - 0.5f));
}

/* CC trilinear (cc_trilinear.cl); pb is unused. */
static inline float f_cc_trilinear(const float *pa, const float *pb, grid g,
                                   float rx, float ry, float rz) {
    (void)pb;
    return trilinear(pa, g, rx, ry, rz);
}

/* Linear DC-spline from 6 edge fetches (dc_linear.cl, whose comments explain the weights). */
static inline float f_dc_linear(const float *pa, const float *pb, grid g,
                                float rx, float ry, float rz) {
    float qx = 2.0f * rx, qy = 2.0f * ry, qz = 2.0f * rz;
    float lx = floor_(qx), ly = floor_(qy), lz = floor_(qz);
    float ox = lx - 2.0f * floor_(0.5f * lx), oy = ly - 2.0f * floor_(0.5f * ly),
          oz = lz - 2.0f * floor_(0.5f * lz);
    float Ex = lx + ox, Ey = ly + oy, Ez = lz + oz;
    float ux = fabsf(qx - Ex), uy = fabsf(qy - Ey), uz = fabsf(qz - Ez);
    float vx = 1.0f - ux, vy = 1.0f - uy, vz = 1.0f - uz;
    int sx = (int)(1.0f - 2.0f * ox), sy = (int)(1.0f - 2.0f * oy), sz = (int)(1.0f - 2.0f * oz);
    int ax = (int)(0.5f * Ex), ay = (int)(0.5f * Ey), az = (int)(0.5f * Ez);
    int bx = ax + mini0(sx), by = ay + mini0(sy), bz = az + mini0(sz);

    float wa0 = vx * vy * vz, wax = ux * vy * vz, way = uy * vx * vz, waz = uz * vx * vy;
    float wb0 = ux * uy * uz, wbx = vx * uy * uz, wby = vy * ux * uz, wbz = vz * ux * uy;
    float cax = wa0 / 3.0f + wax, cay = wa0 / 3.0f + way, caz = wa0 / 3.0f + waz;
    float cbx = wb0 / 3.0f + wbx, cby = wb0 / 3.0f + wby, cbz = wb0 / 3.0f + wbz;
    return cax * edge(pa, g, ax, ay, az, sx, 0, 0, safe_div(0.5f * wax, cax))
         + cay * edge(pa, g, ax, ay, az, 0, sy, 0, safe_div(0.5f * way, cay))
         + caz * edge(pa, g, ax, ay, az, 0, 0, sz, safe_div(0.5f * waz, caz))
         + cbx * edge(pb, g, bx, by, bz, -sx, 0, 0, safe_div(0.5f * wbx, cbx))
         + cby * edge(pb, g, bx, by, bz, 0, -sy, 0, safe_div(0.5f * wby, cby))
         + cbz * edge(pb, g, bx, by, bz, 0, 0, -sz, safe_div(0.5f * wbz, cbz));
}

/* One axis of the GPU Gems 2 ch. 20 tricubic B-spline: fetch positions h0, h1 (index units)
 * and their weights g0, g1, so that 8 trilinear fetches give the 4x4x4 sum. */
static inline void cubic_axis(float r, float *h0, float *h1, float *g0, float *g1) {
    float i = floor_(r), t = r - i, t2 = t * t, t3 = t2 * t, s = 1.0f - t;
    float w0 = s * s * s / 6.0f, w1 = (3.0f * t3 - 6.0f * t2 + 4.0f) / 6.0f;
    float w2 = (-3.0f * t3 + 3.0f * t2 + 3.0f * t + 1.0f) / 6.0f, w3 = t3 / 6.0f;
    *g0 = w0 + w1;
    *g1 = w2 + w3;
    *h0 = i - 1.0f + w1 / *g0;
    *h1 = i + 1.0f + w3 / *g1;
}

static inline float tricubic(const float *p, grid g, float x, float y, float z) {
    float hx0, hx1, gx0, gx1, hy0, hy1, gy0, gy1, hz0, hz1, gz0, gz1;
    cubic_axis(x, &hx0, &hx1, &gx0, &gx1);
    cubic_axis(y, &hy0, &hy1, &gy0, &gy1);
    cubic_axis(z, &hz0, &hz1, &gz0, &gz1);
    float z0 = gy0 * (gx0 * trilinear(p, g, hx0, hy0, hz0) + gx1 * trilinear(p, g, hx1, hy0, hz0))
             + gy1 * (gx0 * trilinear(p, g, hx0, hy1, hz0) + gx1 * trilinear(p, g, hx1, hy1, hz0));
    float z1 = gy0 * (gx0 * trilinear(p, g, hx0, hy0, hz1) + gx1 * trilinear(p, g, hx1, hy0, hz1))
             + gy1 * (gx0 * trilinear(p, g, hx0, hy1, hz1) + gx1 * trilinear(p, g, hx1, hy1, hz1));
    return gz0 * z0 + gz1 * z1;
}

/* BCC tricubic B-spline: mean of a tricubic B-spline per sub-lattice, 16 trilinear fetches. */
static inline float f_bspline_cubic(const float *pa, const float *pb, grid g,
                                    float rx, float ry, float rz) {
    return 0.5f * (tricubic(pa, g, rx, ry, rz)
                   + tricubic(pb, g, rx - 0.5f, ry - 0.5f, rz - 0.5f));
}

/* cos(2 pi x), branch-free so that it vectorizes under any flags (cosf does only with
 * -ffast-math, through glibc's vector math library): reduce to v = |x - round(x)| in [0, 1/2],
 * fold [1/4, 1/2] onto [0, 1/4] by cos(2 pi v) = -cos(2 pi (1/2 - v)), then a Taylor series
 * of cos to theta^12 on [0, pi/2] (truncation error < 1e-9; float rounding ~1e-7). */
static inline float cos2pi(float x) {
    float v = fabsf(x - floor_(x + 0.5f));
    float far = v > 0.25f ? 1.0f : 0.0f;
    float th = 6.28318530718f * (far > 0.0f ? 0.5f - v : v), t2 = th * th;
    float c = 1.0f + t2 * (-1.0f / 2 + t2 * (1.0f / 24 + t2 * (-1.0f / 720 + t2 * (1.0f / 40320
              + t2 * (-1.0f / 3628800 + t2 * (1.0f / 479001600))))));
    return far > 0.0f ? -c : c;
}

/* Cosine-weighted B-splines (cwb_linear.cl, cwb_cubic.cl, cosine_weight.h) at bcl's default
 * lambda = 1: f = W Fa + (1 - W) Fb, W = 1/2 + (cos 2 pi x + cos 2 pi y + cos 2 pi z) / 6. */
static inline float cosine_weight(float rx, float ry, float rz) {
    return 0.5f + (cos2pi(rx) + cos2pi(ry) + cos2pi(rz)) / 6.0f;
}

static inline float f_cwb_linear(const float *pa, const float *pb, grid g,
                                 float rx, float ry, float rz) {
    float w = cosine_weight(rx, ry, rz);
    return w * trilinear(pa, g, rx, ry, rz)
         + (1.0f - w) * trilinear(pb, g, rx - 0.5f, ry - 0.5f, rz - 0.5f);
}

static inline float f_cwb_cubic(const float *pa, const float *pb, grid g,
                                float rx, float ry, float rz) {
    float w = cosine_weight(rx, ry, rz);
    return w * tricubic(pa, g, rx, ry, rz)
         + (1.0f - w) * tricubic(pb, g, rx - 0.5f, ry - 0.5f, rz - 0.5f);
}

/* The exported loop, one per filter. r is clamped to +-2^20 as sample.cl does, so the int
 * conversions stay defined far outside the volume. The bound is read through a volatile once
 * per call: as a literal, gcc folds (int)bound on the clamped paths, leaving the conversion
 * of r conditional, and then (under -ftrapping-math) refuses to if-convert and vectorize. */
static const float limit = 1048576.0f;

/* Threads over points, SIMD lanes within a thread. Dynamic chunks: on a shared 2-core machine
 * a static split waits for whichever thread was preempted (slightly steadier rates here). With
 * AVX-512, ask for 16 lanes: gcc 12 otherwise prefers 256-bit vectors, and 512-bit gathers ran
 * 1.2-2x faster in interleaved runs on the 2-core Xeon this was written on. */
#ifdef __AVX512F__
#define CEILING_OMP _Pragma("omp parallel for simd simdlen(16) schedule(simd: dynamic, 16384)")
#else
#define CEILING_OMP _Pragma("omp parallel for simd schedule(simd: dynamic, 16384)")
#endif

#define CEILING(name)                                                                          \
    void ceiling_##name(const float *restrict vol, int nx, int ny, int nz,                     \
                        const float *restrict points, long n, const float origin[3],           \
                        const float inv_h[3], float *restrict out) {                           \
        grid g = {nx, ny, nz};                                                                 \
        const float *pa = vol, *pb = vol + (long)nx * ny * nz;                                 \
        const float ox = origin[0], oy = origin[1], oz = origin[2];                            \
        const float hx = inv_h[0], hy = inv_h[1], hz = inv_h[2];                               \
        const float lim = *(const volatile float *)&limit;                                     \
        CEILING_OMP                                                                            \
        for (long q = 0; q < n; ++q) {                                                         \
            float rx = (points[3 * q] - ox) * hx;                                              \
            float ry = (points[3 * q + 1] - oy) * hy;                                          \
            float rz = (points[3 * q + 2] - oz) * hz;                                          \
            rx = minf(maxf(rx, -lim), lim);                                                    \
            ry = minf(maxf(ry, -lim), lim);                                                    \
            rz = minf(maxf(rz, -lim), lim);                                                    \
            out[q] = f_##name(pa, pb, g, rx, ry, rz);                                          \
        }                                                                                      \
    }

CEILING(box_nearest)
CEILING(box_linear)
CEILING(bspline_linear)
CEILING(dc_linear)
CEILING(cc_trilinear)
CEILING(bspline_cubic)
CEILING(cwb_linear)
CEILING(cwb_cubic)

/* OpenMP threads the loops will use (0: built without OpenMP), so the caller can refuse. */
int ceiling_threads(void) {
#ifdef _OPENMP
    return omp_get_max_threads();
#else
    return 0;
#endif
}

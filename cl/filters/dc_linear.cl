/* Linear DC-spline (Domonkos & Csebfalvi 2010): trilinear interpolation on the dense CC
 * lattice of spacing h/2, whose mixed-parity points are the mean of their two BCC neighbours
 * along the odd-one-out axis. In one dense cell the all-even corner E is an a sample, the
 * all-odd corner O a b sample, and the six mixed corners each average the corner sample
 * with one more sample of the same sub-lattice along one axis. Each of those three pairs
 * per sub-lattice is one linear fetch along a lattice edge: 6 lookups. */

/* One axis of the dense cell around r (a-index units), in dense index units q = 2r: the cell's
 * all-even corner E, the step from E into the cell (+-1), the trilinear coordinate u = |q - E|
 * from E, and E's a-index. */
inline void bcl_dc_axis(float r, float *u, int *step, int *ea) {
    float q = 2.0f * r;
    float lo = bcl_floor(q);
    float odd = lo - 2.0f * bcl_floor(0.5f * lo);  /* parity of the cell's lower corner */
    float E = lo + odd;
    *u = fabs(q - E);
    *step = convert_int(1.0f - 2.0f * odd);
    *ea = convert_int(0.5f * E);
}

/* The dense cell around r: per axis u and the step (bcl_dc_axis), E's a-index and O's
 * b-index. */
typedef struct {
    float ux, uy, uz;
    int sx, sy, sz;
    int3 ea, eb;
} bcl_dc_cell;

inline bcl_dc_cell bcl_dc_cell_at(float3 r) {
    bcl_dc_cell c;
    int ax, ay, az;
    bcl_dc_axis(r.x, &c.ux, &c.sx, &ax);
    bcl_dc_axis(r.y, &c.uy, &c.sy, &ay);
    bcl_dc_axis(r.z, &c.uz, &c.sz, &az);
    c.ea = (int3)(ax, ay, az);                                             /* a-index of E */
    c.eb = (int3)(ax + min(c.sx, 0), ay + min(c.sy, 0), az + min(c.sz, 0));  /* b-index of O */
    return c;
}

float bcl_dc_linear_index(BCL_VOLUME_PARAMS, float3 r) {
    bcl_dc_cell cell = bcl_dc_cell_at(r);
    float ux = cell.ux, uy = cell.uy, uz = cell.uz;
    int sx = cell.sx, sy = cell.sy, sz = cell.sz;
    int3 ea = cell.ea, eb = cell.eb;
    float vx = 1.0f - ux, vy = 1.0f - uy, vz = 1.0f - uz;

    /* Dense-corner weights: wa0 at E, wa_i at E + dir_i e_i (mixed: mean of a(E) and
     * a(E + 2 dir_i e_i)); wb0 at O, wb_i at O - dir_i e_i (mean of b(O), b(O - 2 dir_i e_i)). */
    float wa0 = vx * vy * vz;
    float wax = ux * vy * vz, way = uy * vx * vz, waz = uz * vx * vy;
    float wb0 = ux * uy * uz;
    float wbx = vx * uy * uz, wby = vy * ux * uz, wbz = vz * ux * uy;

    /* Split the corner weight evenly over the three fetches of its sub-lattice. */
    float cax = wa0 / 3.0f + wax, cay = wa0 / 3.0f + way, caz = wa0 / 3.0f + waz;
    float cbx = wb0 / 3.0f + wbx, cby = wb0 / 3.0f + wby, cbz = wb0 / 3.0f + wbz;

    return cax * bcl_edge_a(BCL_VOLUME_ARGS, ea, (int3)(sx, 0, 0), bcl_div(0.5f * wax, cax))
         + cay * bcl_edge_a(BCL_VOLUME_ARGS, ea, (int3)(0, sy, 0), bcl_div(0.5f * way, cay))
         + caz * bcl_edge_a(BCL_VOLUME_ARGS, ea, (int3)(0, 0, sz), bcl_div(0.5f * waz, caz))
         + cbx * bcl_edge_b(BCL_VOLUME_ARGS, eb, (int3)(-sx, 0, 0), bcl_div(0.5f * wbx, cbx))
         + cby * bcl_edge_b(BCL_VOLUME_ARGS, eb, (int3)(0, -sy, 0), bcl_div(0.5f * wby, cby))
         + cbz * bcl_edge_b(BCL_VOLUME_ARGS, eb, (int3)(0, 0, -sz), bcl_div(0.5f * wbz, cbz));
}

/* Value and gradient (a-index units): trilinear on the dense cell, so its derivative along
 * each axis is the bilinear blend of the four corner differences across that axis, times
 * du/dr = 2 step. The 8 corners come from the 8 samples they average (a(E) and its 3
 * neighbours E + step_i e_i, b(O) and its 3 neighbours O - step_i e_i), each read alone, as
 * an edge's end (t = 0 or 1): 8 fetches. Piecewise trilinear: no Hessian. */
void bcl_dc_linear_grad_index(BCL_VOLUME_PARAMS, float3 r, float *d) {
    bcl_dc_cell cell = bcl_dc_cell_at(r);
    float ux = cell.ux, uy = cell.uy, uz = cell.uz;
    int sx = cell.sx, sy = cell.sy, sz = cell.sz;
    int3 ea = cell.ea, eb = cell.eb;
    float vx = 1.0f - ux, vy = 1.0f - uy, vz = 1.0f - uz;
    int3 stx = (int3)(sx, 0, 0), sty = (int3)(0, sy, 0), stz = (int3)(0, 0, sz);
    int3 btx = (int3)(-sx, 0, 0), bty = (int3)(0, -sy, 0), btz = (int3)(0, 0, -sz);
    float a0 = bcl_edge_a(BCL_VOLUME_ARGS, ea, stx, 0.0f);
    float b0 = bcl_edge_b(BCL_VOLUME_ARGS, eb, btx, 0.0f);
    /* corners c<x><y><z> by their offsets from E into the cell */
    float c000 = a0, c111 = b0;
    float c100 = 0.5f * (a0 + bcl_edge_a(BCL_VOLUME_ARGS, ea, stx, 1.0f));
    float c010 = 0.5f * (a0 + bcl_edge_a(BCL_VOLUME_ARGS, ea, sty, 1.0f));
    float c001 = 0.5f * (a0 + bcl_edge_a(BCL_VOLUME_ARGS, ea, stz, 1.0f));
    float c011 = 0.5f * (b0 + bcl_edge_b(BCL_VOLUME_ARGS, eb, btx, 1.0f));
    float c101 = 0.5f * (b0 + bcl_edge_b(BCL_VOLUME_ARGS, eb, bty, 1.0f));
    float c110 = 0.5f * (b0 + bcl_edge_b(BCL_VOLUME_ARGS, eb, btz, 1.0f));
    float fx = vz * (vy * (c100 - c000) + uy * (c110 - c010))
             + uz * (vy * (c101 - c001) + uy * (c111 - c011));
    float fy = vz * (vx * (c010 - c000) + ux * (c110 - c100))
             + uz * (vx * (c011 - c001) + ux * (c111 - c101));
    float fz = vy * (vx * (c001 - c000) + ux * (c101 - c100))
             + uy * (vx * (c011 - c010) + ux * (c111 - c110));
    d[0] = vz * (vy * (vx * c000 + ux * c100) + uy * (vx * c010 + ux * c110))
         + uz * (vy * (vx * c001 + ux * c101) + uy * (vx * c011 + ux * c111));
    d[1] = 2.0f * sx * fx;
    d[2] = 2.0f * sy * fy;
    d[3] = 2.0f * sz * fz;
}

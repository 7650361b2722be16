"""Empty-space skipping: the bound it rests on, the grid, and that it changes no pixel."""
import numpy as np
import pytest

import bcl
from bcl.filters.registry import FILTERS, filters_for, get_filter
from bcl.kernels.precision import stored_volume
from bcl.lattice.volume import VOLUMES
from bcl.rendering.blocks import (
    BLOCK_CELLS,
    DISTANCE_CAP,
    PACKET_BLOCK_CELLS,
    ROUNDING,
    THICK,
    block_cells_for,
    block_grid,
    distance_field,
)
from support.coverage import FULL, one_per_reach, tiered
from support.references import reference, world_to_index
from support.render_reference import first_hit, pixel_directions

B = BLOCK_CELLS


def windows(volume, r, reach):
    """(min, max) of the samples a filter of `reach` may read at a-index points r (N, 3):
    per coset and axis, own indices in [floor(r) - reach + 1, floor(r) + reach] where the
    coset is not shifted along the axis, [floor(r) - reach, floor(r) + reach] where it is
    (BCC's b on every axis, FCC's c1..c3 on two), clamped (the contract of
    bcl/rendering/blocks.py)."""
    fl = np.floor(r).astype(int)
    n = np.array(volume.shape[::-1])
    lo, hi = np.full(len(r), np.inf), np.full(len(r), -np.inf)
    for plane, offset in zip(volume.planes, volume.descriptor.offsets, strict=True):
        below = np.where(np.array(offset) > 0, reach, reach - 1)   # (x, y, z)
        for p in range(len(r)):
            i0 = np.clip(fl[p] - below, 0, n - 1)
            i1 = np.clip(fl[p] + reach, 0, n - 1)
            w = plane[i0[2]:i1[2] + 1, i0[1]:i1[1] + 1, i0[0]:i1[0] + 1]
            lo[p], hi[p] = min(lo[p], w.min()), max(hi[p], w.max())
    return lo, hi


def probe_points(volume, count, seed):
    """a-index points in the volume, half of them snapped to 1/8 (faces, edges, vertices)."""
    rng = np.random.default_rng(seed)
    n = np.array(volume.shape[::-1])
    r = rng.random((count, 3)) * (n - 1)
    r[: count // 2] = np.round(r[: count // 2] * 8) / 8
    return r


def spiky(lattice="bcc"):
    """Sparse spikes of both signs on every coset: a value escaping the window shows."""
    rng = np.random.default_rng(5)
    shape = (6, 7, 8)
    cosets = [rng.random(shape) * (rng.random(shape) < 0.3) * rng.choice([-3, 5], shape)
              for _ in range(bcl.LATTICES[lattice].cosets)]
    return VOLUMES[lattice](*cosets, spacing=(0.5, 0.7, 1.3), origin=(-1.2, 0.3, 2.0))


def single_spikes(volume):
    """One volume per coset with a single spike in that coset (the others zero), placed so
    that points around it fall in every part of the reach."""
    count = len(volume.planes)
    spikes = []
    for s in range(count):
        planes = [np.zeros(volume.shape) for _ in range(count)]
        planes[s][(3, 3, 4) if s == 0 else (2, 4, 3)] = 1.0
        spikes.append(VOLUMES[volume.lattice](*planes, spacing=volume.spacing,
                                              origin=volume.origin))
    return spikes


@pytest.mark.parametrize("name", [*filters_for("bcc"), *filters_for("cc"), *filters_for("fcc"),
                                  pytest.param("cwb-cubic:lam=0.3", marks=FULL)])
def test_every_filter_stays_within_the_samples_its_reach_names(name, device):
    """The bound skipping rests on: each filter's value lies between the min and max of the
    samples of its reach (float32 rounding aside). Checked on sparse spikes of both signs and
    on a single spike in each coset, at random points and at points on faces, edges and
    vertices of the cells. With one less reach the reach-2 filters escape it on the single
    spikes: the check can fail. A filter with negative weights (the FCC cosine-weighted ones)
    stays within the range widened by its Filter.overshoot, and leaves the plain range."""
    f = get_filter(name)
    spikes = spiky(f.lattice)
    volumes = [spikes, *single_spikes(spikes)]
    if f.lattice == "cc":
        volumes = [bcl.CCVolume(v.a, spacing=0.4) for v in volumes]
    escaped = overshot = False
    for vol in volumes:
        r = probe_points(vol, 600, seed=2)
        world = np.asarray(vol.origin) + r * np.asarray(vol.spacing)
        v = bcl.sample(vol, world, f, device=device, storage="buffer")
        lo, hi = windows(vol, r, f.reach)
        tol = ROUNDING * np.maximum(np.abs(lo), np.abs(hi))   # as the grid widens its ranges
        spread = f.overshoot * (hi - lo)
        assert np.all(v >= lo - spread - tol) and np.all(v <= hi + spread + tol)
        overshot |= bool(np.any((v < lo - tol) | (v > hi + tol)))
        if f.reach >= 2:
            lo, hi = windows(vol, r, f.reach - 1)
            spread = f.overshoot * (hi - lo)
            escaped |= bool(np.any((v < lo - spread - tol) | (v > hi + spread + tol)))
    assert escaped or f.reach < 2
    assert overshot == (f.overshoot > 0)


def thick_slices(volume):
    """`volume`'s samples with its slices THICK times as far apart as its pixels (the least
    anisotropy whose blocks get fewer cells along z: half as many)."""
    h = min(volume.spacing)
    return bcl.BCCVolume(volume.a, volume.b, spacing=(h, h, THICK * h), origin=volume.origin)


@pytest.mark.parametrize("lattice, spacing, per_axis", [
    ("bcc", (0.5, 0.7, 0.9), (B, B, B)),
    ("bcc", (0.5, 0.5, 0.5 * THICK), (B, B, B // 2)),
    ("fcc", (0.5, 0.7, 0.9), (B, B, B)),
])
def test_block_grid_matches_a_loop_over_blocks(lattice, spacing, per_axis):
    """Over every coset (FCC's are shifted along two axes each, so each grows its blocks by
    a different amount per axis), with blocks shorter along thick slices."""
    spikes = spiky(lattice)
    vol = VOLUMES[lattice](*spikes.planes, spacing=spacing, origin=spikes.origin)
    assert block_cells_for(vol.spacing, B) == per_axis
    for reach in (1, 2):
        grid = block_grid(vol, reach)
        nz, ny, nx = vol.shape
        bx, by, bz = per_axis
        assert grid.shape == (-(-nz // bz), -(-ny // by), -(-nx // bx), 2)
        offsets = np.array(np.meshgrid(*map(range, per_axis))).reshape(3, -1).T
        for k, j, i in np.ndindex(grid.shape[:3]):
            cells = np.array([[i, j, k]]) * per_axis + offsets
            cells = cells[np.all(cells < [nx, ny, nz], axis=1)]
            lo, hi = windows(vol, cells.astype(float), reach)
            margin = ROUNDING * max(abs(lo.min()), abs(hi.max()))
            np.testing.assert_allclose(grid[k, j, i], (lo.min() - margin, hi.max() + margin),
                                       rtol=0, atol=1e-6)
    assert block_grid(vol, 1) is block_grid(vol, 1)   # made once per volume


def test_blocks_are_shorter_only_along_thick_slices():
    """A block is `cells` a-cells along every axis less than THICK times as coarse as the
    finest, and about as long in world units as along the finest axis on the others (so a
    CT's 5 mm slices do not make 8-slice blocks), never less than one cell."""
    assert block_cells_for((0.5, 0.7, 0.99), 8) == (8, 8, 8)
    assert block_cells_for((0.57, 0.57, 5.0), 8) == (8, 8, 1)   # a chest CT's spacing
    assert block_cells_for((2.0, 0.5, 0.5), 8) == (2, 8, 8)
    assert block_cells_for((0.1, 0.1, 10.0), 4) == (4, 4, 1)
    for bad in (0, -1, 2.5, True):
        with pytest.raises(ValueError, match="positive whole number"):
            block_cells_for((1.0, 1.0, 1.0), bad)


def chebyshev_by_brute_force(targets, cap):
    """Per block, the largest per-axis offset to the nearest of `targets`, by a loop over
    every pair of blocks (cap where there is none)."""
    where = np.argwhere(targets)
    out = np.full(targets.shape, cap)
    for index in np.ndindex(*targets.shape):
        if len(where):
            out[index] = min(cap, np.abs(where - index).max(axis=1).min())
    return out


@pytest.mark.parametrize("density", [0.0, 0.02, 0.3, 1.0])
def test_distance_field_is_the_chessboard_distance_to_the_nearest_block_of_the_other_kind(
        density):
    """What a ray's jump rests on: every block within d - 1 of a block at distance d > 0
    cannot matter; every block within e - 1 of one at -e matters (cl/rendering/skip.h).
    Random grids cut on every axis, none and all mattering."""
    rng = np.random.default_rng(int(density * 100))
    for shape, cap in (((6, 7, 9), DISTANCE_CAP), ((5, 4, 11), 3)):
        matters = rng.random(shape) < density
        d = distance_field(matters, cap)
        assert d.shape == shape and d.dtype == np.int32
        want = np.where(matters, -chebyshev_by_brute_force(~matters, cap),
                        chebyshev_by_brute_force(matters, cap))
        np.testing.assert_array_equal(d, want)


# Single samples per coset on the faces, edges and corners of blocks (as many lists as FCC
# has cosets; BCC takes the first two).
THIN_POINTS = ([(B, 5, 6), (B - 1, B, 2), (2 * B, 2 * B - 1, B)],
               [(6, B - 1, B - 1), (B, 2 * B, 2 * B), (3, 2, 2 * B - 1)],
               [(B - 1, 6, B), (2 * B - 1, B - 1, 3), (5, 2 * B, 2 * B - 1)],
               [(2, B, B - 1), (B, 3, 2 * B), (2 * B - 1, 2 * B - 1, 6)])


def thin_features(lattice="bcc"):
    """Single samples on the faces, edges and corners of blocks, in every coset, on an
    anisotropic lattice: what a block grown too little would cut."""
    planes = [np.zeros((13, 14, 15)) for _ in range(bcl.LATTICES[lattice].cosets)]
    for plane, points in zip(planes, THIN_POINTS):
        for k, j, i in points:
            plane[k, j, i] = 1.0
    return VOLUMES[lattice](*planes, spacing=(0.5, 0.4, 0.3), origin=(-1.0, 0.5, 0.2))


def cameras(volume):
    """Oblique views and axis views from eyes on block faces (rays running in a face)."""
    (x0, x1), (y0, y1), (z0, z1) = volume.bounds
    hx, hy, _ = volume.spacing
    face_x, face_y = volume.origin[0] + B * hx, volume.origin[1] + B * hy
    return [bcl.Camera.framing(volume.bounds, 30, 20), bcl.Camera.framing(volume.bounds, 200, -35),
            bcl.Camera((face_x, face_y, z1 + 5), (face_x, face_y, z0), (0, 1, 0), 30),
            bcl.Camera((face_x, y1 + 6, (z0 + z1) / 2), (face_x, y0, (z0 + z1) / 2), (0, 0, 1), 25)]


THIN_TF = bcl.TransferFunction.from_colormap("viridis", [(0.05, 0), (0.6, 0.8)])
MODES = {
    "iso": dict(iso=0.1),
    "dvr": dict(tf=THIN_TF),
    "dvr-preintegrated": dict(tf=THIN_TF, preintegrated=True),
    "mip": dict(),
}


BCC_FILTERS = [n for n, f in FILTERS.items() if f.lattice == "bcc"]
# Every mode with one filter per reach: what skipping reads of a filter is its reach (how
# far blocks grow), and of a mode its block test, so these pairs cover both (each case
# builds two render programs; the full grid took ten minutes on two cores); that every
# filter's reach holds the samples it reads is test_every_filter_stays_within_the_samples_
# its_reach_names'. The FCC filters in dvr, one per reach: their cosets and reaches are what
# the grid must cover (the modes' block tests are the same on every lattice).
FCC_FILTERS = filters_for("fcc")
FIRST_BORDER_CASES = {*(("dvr", n) for n in one_per_reach(FCC_FILTERS)
                        if FILTERS[n].reach == 1),   # FCC's reach 2: the second tier
                      *((m, n) for m in MODES for n in one_per_reach(BCC_FILTERS)
                        if FILTERS[n].reach == 1 or m in ("iso", "dvr"))}
# the other BCC and FCC filters in dvr, reach 2's pre-integrated dvr and mip: the second tier
BORDER_CASES = tiered(sorted(FIRST_BORDER_CASES
                             | {("dvr", n) for n in (*BCC_FILTERS, *FCC_FILTERS)}),
                      lambda case: case in FIRST_BORDER_CASES)


@pytest.mark.parametrize("mode, name", BORDER_CASES)
def test_skipping_changes_no_pixel_near_block_borders(mode, name, device):
    """Bit for bit: skipping jumps only samples whose values cannot matter, of the same
    sequence, so the image and depth are identical with and without it."""
    vol = thin_features(FILTERS[name].lattice)
    settings = dict(MODES[mode])
    preintegrated = settings.pop("preintegrated", False)
    made = dict(mode=mode.split("-")[0], device=device, storage="buffer")
    # blocks of B cells; and of one cell, whose cubes (distances of several blocks) the
    # features' faces, edges and corners cut too, so that rays jump whole cubes beside
    # them (the same program: the block size is the host's)
    on_r = bcl.Renderer(vol, name, skipping=True, block_cells=B, **made)
    fine_r = bcl.Renderer(vol, name, skipping=True, block_cells=1, **made)
    off_r = bcl.Renderer(vol, name, skipping=False, **made)
    seen = []
    for camera in cameras(vol):
        on, fine, off = (r.frame(camera, (31, 23), return_depth=True,
                                 preintegrated=preintegrated, **settings)
                         for r in (on_r, fine_r, off_r))
        for got in (on, fine):
            np.testing.assert_array_equal(got[0], off[0])
            np.testing.assert_array_equal(got[1], off[1])
        seen.append(on[0][..., 3].any())
    assert all(seen)   # the features are in every view


@pytest.fixture(scope="module")
def stent():
    return bcl.datasets.stent()


STENT_TF = bcl.TransferFunction.from_colormap("bone", [(8, 0), (12, 0.3), (30, 0.9)])


def gap_tf() -> bcl.TransferFunction:
    """1024 entries (more than the pre-integrated table's 256 grid points) with two opaque
    bands and a transparent gap between them: a block whose values lie in the gap is
    transparent entry by entry, but the pre-integrated table, read between its grid points,
    meets the bands' edges (cl/rendering/tf.h widens the block test to whole grid cells)."""
    table = np.zeros((1024, 4))
    table[:, :3] = 0.8
    table[100:300, 3] = table[700:900, 3] = 0.3
    return bcl.TransferFunction(table, (0.0, 40.0))


STENT = {
    "iso": dict(iso=10.0),
    "dvr": dict(tf=STENT_TF, shading=bcl.Shading()),
    "dvr-preintegrated": dict(tf=STENT_TF, preintegrated=True),
    "dvr-preintegrated-1024": dict(tf=gap_tf(), preintegrated=True),
    "mip": dict(window=(15, 30)),
}


# every mode on buffers; on images iso in the first tier, the others in the second
@pytest.mark.parametrize("mode, storage", tiered(
    [(m, s) for m in STENT for s in ("buffer", "image")],
    lambda c: (c[1] == "buffer" and c[0] != "dvr-preintegrated") or c[0] == "iso"))
def test_skipping_changes_no_pixel_on_the_stent(mode, stent, device, storage):
    kw = dict(mode=mode.split("-")[0], return_depth=True, size=(96, 80), device=device,
              storage=storage, **STENT[mode])
    for camera in (None, bcl.Camera.framing(stent.bounds, 110, -25)):
        on = bcl.render(stent, "box-linear", camera=camera, skipping=True, **kw)
        off = bcl.render(stent, "box-linear", camera=camera, skipping=False, **kw)
        np.testing.assert_array_equal(on[0], off[0])
        np.testing.assert_array_equal(on[1], off[1])
        assert on[0][..., 3].any()


def tf_alpha_reaches_above_zero(tf, lo, hi):
    """Whether the transfer function's opacity, linear between its entries, exceeds zero
    anywhere in [lo, hi]: at the ends or at an entry between them."""
    t_lo, t_hi = tf.value_range
    x = np.linspace(t_lo, t_hi, len(tf))
    alpha = tf.table[:, 3]
    ends = np.interp([lo, hi], x, alpha)
    inside = alpha[(x > lo) & (x < hi)]
    return ends.max() > 0 or (inside.size > 0 and inside.max() > 0)


def test_blocks_that_matter_follow_the_modes_rules(stent, device):
    """The device's block test (the mode's own `_matters`, one source for the kernel and
    the host's distance field) against the modes' rules in numpy over the same grid: iso,
    a block whose maximum reaches the iso-value; dvr, a block whose value range meets
    non-zero opacity (a block within 1e-3 of a table entry may err on the side of
    mattering). The programs of the stent's buffer cases."""
    grid = None
    for mode, settings in (("iso", STENT["iso"]), ("dvr", STENT["dvr"])):
        r = bcl.Renderer(stent, "box-linear", mode=mode, device=device, storage="buffer",
                         skipping=True)
        grid = block_grid(stored_volume(stent, r.precision), r.filter.reach, r._cells,
                          r.filter.overshoot)
        got = r.block_matters(**settings)
        lo, hi = grid[..., 0], grid[..., 1]
        if mode == "iso":
            want = hi >= settings["iso"]
            np.testing.assert_array_equal(got, want)
        else:
            tf = settings["tf"]
            want = np.array([tf_alpha_reaches_above_zero(tf, a, b)
                             for a, b in zip(lo.ravel(), hi.ravel())]).reshape(lo.shape)
            assert np.all(got[want])   # safe: every block with opacity matters
            t_lo, t_hi = tf.value_range
            index = (np.stack([lo, hi]) - t_lo) * (len(tf) - 1) / (t_hi - t_lo)
            clear = np.all(np.abs(index - np.round(index)) > 1e-3, axis=0)
            np.testing.assert_array_equal(got[clear], want[clear])
        assert 0.05 < want.mean() < 0.95   # both kinds of block
    mip = bcl.Renderer(stent, "box-linear", mode="mip", device=device, storage="buffer",
                       skipping=True)
    assert mip.block_matters(**STENT["mip"]).all()   # tested per ray, with its maximum


def test_skipping_changes_no_pixel_on_thick_slices(device):
    """Blocks shorter along thick slices (block_cells_for): the same pixels with and
    without skipping, in packets, single samples on the blocks' faces, edges and corners
    along the thick axis too (the programs of the stent's buffer cases)."""
    vol = thick_slices(thin_features())
    cx, cy, cz = block_cells_for(vol.spacing, PACKET_BLOCK_CELLS)
    assert cz < cx == cy == PACKET_BLOCK_CELLS
    a, b = np.zeros(vol.shape), np.zeros(vol.shape)
    for plane, points in ((a, [(cz, 5, 6), (2 * cz - 1, cy, 2), (3 * cz, cy - 1, cx)]),
                          (b, [(cz + 1, cy - 1, cx - 1), (2 * cz, 1, cx), (3, 2, cx - 1)])):
        for k, j, i in points:
            plane[k, j, i] = 20.0
    vol = bcl.BCCVolume(a, b, spacing=vol.spacing, origin=vol.origin)
    (x0, x1), (y0, y1), (z0, z1) = vol.bounds
    face_x = vol.origin[0] + cx * vol.spacing[0]
    face_z = vol.origin[2] + cz * vol.spacing[2]
    views = [bcl.Camera.framing(vol.bounds, 30, 20), bcl.Camera.framing(vol.bounds, 200, -35),
             bcl.Camera((face_x, y1 + 6, face_z), (face_x, y0, face_z), (0, 0, 1), 25)]
    for mode in ("iso", "dvr", "mip"):
        kw = dict(mode=mode, device=device, storage="buffer")
        on_r, off_r = (bcl.Renderer(vol, "box-linear", skipping=s, **kw) for s in (True, False))
        assert on_r.skipping
        for camera in views:
            on, off = (r.frame(camera, (31, 23), return_depth=True, **STENT[mode])
                       for r in (on_r, off_r))
            np.testing.assert_array_equal(on[0], off[0])
            np.testing.assert_array_equal(on[1], off[1])
            assert on[0][..., 3].any()


def test_analytic_renders_without_a_grid(device):
    ml = bcl.datasets.marschner_lobb(16)
    assert not bcl.Renderer(ml, "analytic", device=device).skipping
    assert not bcl.Renderer(ml, "analytic", device=device, skipping=True).skipping
    assert bcl.Renderer(ml, "box-linear", device=device, skipping=True).skipping
    assert not bcl.Renderer(ml, "box-linear", device=device, skipping=False).skipping


@pytest.mark.parametrize("storage", ["image", "buffer"])
@pytest.mark.parametrize("mode", ["iso", "dvr", "mip"])
def test_skipping_by_default_for_dvr_and_iso_not_mip(
        device, storage, mode):
    r = bcl.Renderer(bcl.datasets.marschner_lobb(16), "box-linear", mode=mode, device=device,
                     storage=storage)
    assert r.skipping == (mode in ("dvr", "iso"))
    assert r._cells == (BLOCK_CELLS if r.rays == 1 else PACKET_BLOCK_CELLS)


def test_skipping_keeps_what_a_filter_with_negative_weights_reaches_beyond_the_samples(device):
    """fcc-cwb-linear on cosets (0, 1, 1, 1) is 1 - W_0, up to 1.5 where every cosine is -1
    (W_0 = -1/2): an iso-value above the samples' maximum still has a surface (blobs half a
    cell wide, marched a tenth of a cell apart), which neither the data-range check nor a
    skipping block may drop (Filter.overshoot). Hit masks as the numpy ray caster's on the
    float64 reference (grazing rays aside)."""
    shape = (6, 6, 6)
    vol = bcl.FCCVolume(np.zeros(shape), *(np.ones(shape),) * 3, spacing=0.3,
                        origin=(-0.75,) * 3)
    camera = bcl.Camera.orbit((0.0, 0.0, 0.0), azimuth=30, elevation=20, distance=4.0, fov=30)
    w, h = 32, 24
    _, depth = bcl.render(vol, "fcc-cwb-linear", iso=1.25, camera=camera, size=(w, h),
                          step=0.03, skipping=True, return_depth=True, device=device,
                          storage="buffer")

    def value(x, y, z):
        p = np.stack([np.ravel(x), np.ravel(y), np.ravel(z)], axis=1)
        return reference("fcc-cwb-linear", vol, world_to_index(p, vol.origin, vol.spacing))

    dirs = pixel_directions(camera.eye, camera.target, camera.up, camera.fov, w, h)
    ref = first_hit(value, camera.eye, dirs, vol.bounds, 1.25, 0.006)
    assert np.isfinite(ref).mean() > 0.1
    assert (np.isfinite(depth) == np.isfinite(ref)).mean() > 0.97

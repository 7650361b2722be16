"""The lattice descriptors and the FCC volume: cosets at their offsets, checked like BCC's."""
import itertools
from fractions import Fraction

import numpy as np
import pytest

import bcl

HALF = Fraction(1, 2)


def test_descriptors_hold_each_lattice_cosets():
    fcc = [(0, 0, 0), (0, HALF, HALF), (HALF, 0, HALF), (HALF, HALF, 0)]
    want = {"cc": [(0, 0, 0)], "bcc": [(0, 0, 0), (HALF, HALF, HALF)], "fcc": fcc}
    assert set(bcl.LATTICES) == set(want)
    for name, offsets in want.items():
        lat = bcl.LATTICES[name]
        assert lat.name == name and lat.cosets == len(offsets) == len(lat.coset_names)
        assert [tuple(Fraction(v) for v in o) for o in lat.offsets] == offsets   # exactly
    assert bcl.LATTICES["bcc"].coset_names == ("a", "b")


def test_volumes_read_their_descriptor():
    shape = (2, 3, 4)
    volumes = [bcl.CCVolume(np.zeros(shape)), bcl.BCCVolume(np.zeros(shape), np.zeros(shape)),
               bcl.FCCVolume(*[np.zeros(shape)] * 4)]
    for v in volumes:
        assert v.descriptor is bcl.LATTICES[v.lattice]
        assert len(v.planes) == v.descriptor.cosets and v.samples == 24 * len(v.planes)


def _brute_force(f, shape, origin, spacing, offsets):
    """Each coset's samples, point by point: f at origin + h * ((i, j, k) + offset)."""
    out = []
    for off in offsets:
        c = np.empty(shape)
        for k, j, i in itertools.product(*(range(n) for n in shape)):
            x, y, z = (o + h * (n + d) for o, h, n, d in zip(origin, spacing, (i, j, k), off))
            c[k, j, i] = f(x, y, z)
        out.append(c)
    return out


@pytest.mark.parametrize("cls", [bcl.CCVolume, bcl.BCCVolume, bcl.FCCVolume])
def test_from_function_puts_each_coset_at_its_offset(cls):
    """coset s's [k, j, i] is f at origin + h * ((i, j, k) + offsets[s]), anisotropic h."""
    def f(x, y, z):
        return np.sin(x) + 2 * np.cos(3 * y) + z * z

    shape, bounds = (3, 4, 5), ((-1.0, 1.0), (0.0, 3.0), (2.0, 3.0))
    v = cls.from_function(f, shape, bounds)
    spacing = tuple((hi - lo) / (n - 1) for (lo, hi), n in zip(bounds, shape[::-1]))
    origin = tuple(lo for lo, _ in bounds)
    np.testing.assert_allclose(v.spacing, spacing)
    assert v.origin == origin
    want = _brute_force(f, shape, origin, spacing,
                        [tuple(float(d) for d in o) for o in bcl.LATTICES[cls.lattice].offsets])
    assert len(v.planes) == len(want)
    for got, ref in zip(v.planes, want):
        np.testing.assert_allclose(got, ref, rtol=1e-6, atol=1e-6)   # float32 samples
    assert v.signal is f


def test_fcc_volume_keeps_read_only_copies_and_placement():
    cosets = [np.full((2, 3, 4), s, dtype=np.int16) for s in range(4)]
    v = bcl.FCCVolume(*cosets, spacing=(1, 2, 3), origin=(4, 5, 6))
    cosets[1][0, 0, 0] = 99
    assert [float(p[0, 0, 0]) for p in v.planes] == [0, 1, 2, 3]
    assert all(p.dtype == np.float32 and not p.flags.writeable for p in v.planes)
    assert v.shape == (2, 3, 4) and v.spacing == (1, 2, 3) and v.origin == (4, 5, 6)
    assert v.value_range == (0, 3)
    assert repr(v).startswith("FCCVolume(4x3x2 x 4, spacing=(1.0, 2.0, 3.0)")


GOOD = np.zeros((2, 3, 4))


@pytest.mark.parametrize("cosets, kwargs, error, match", [
    ([GOOD] * 3, {}, ValueError, r"takes 4 cosets \(c0, c1, c2, c3\), got 3"),
    ([GOOD] * 5, {}, ValueError, "takes 4 cosets.*got 5"),
    ([GOOD] * 4 + [0.5], {}, ValueError, "got 5; spacing and origin go by keyword"),
    ([GOOD, GOOD, np.zeros((2, 3, 5)), GOOD], {}, ValueError,
     r"c0, c1, c2 and c3 must have the same shape.*\(2, 3, 5\)"),
    ([GOOD] * 4, {"spacing": np.inf}, ValueError, "spacing must be positive and finite"),
    ([GOOD] * 4, {"spacing": 0}, ValueError, "spacing must be positive and finite"),
    ([GOOD] * 4, {"origin": (0, np.nan, 0)}, ValueError, "origin must be finite"),
    ([GOOD, GOOD.astype(complex), GOOD, GOOD], {}, TypeError, "c1 must hold real numbers"),
    ([GOOD, GOOD, GOOD, np.zeros((2, 3))], {}, ValueError, "c3 must be a 3D array"),
    ([GOOD, GOOD, np.full((2, 3, 4), np.nan), GOOD], {}, ValueError, "c2 holds 24 NaN"),
])
def test_fcc_volume_refuses_bad_cosets(cosets, kwargs, error, match):
    with pytest.raises(error, match=match):
        bcl.FCCVolume(*cosets, **kwargs)


def test_marschner_lobb_on_every_lattice_at_equal_samples():
    assert {lat: bcl.datasets.edge_matching(64, lat) for lat in bcl.LATTICES} == {
        "cc": 81, "bcc": 64, "fcc": 51}
    fcc = bcl.datasets.marschner_lobb(lattice="fcc", n=51)
    assert isinstance(fcc, bcl.FCCVolume) and fcc.samples == 51**3 * 4 == 530_604
    assert fcc.bounds == ((-1, 1),) * 3 and fcc.signal.fm == 6


@pytest.mark.parametrize("lattice", ["cc", "bcc", "fcc"])
def test_marschner_lobb_samples_the_signal_at_each_coset(lattice):
    n = 5
    v = bcl.datasets.marschner_lobb(n, lattice=lattice)
    h = 2 / (n - 1)
    want = _brute_force(bcl.signals.marschner_lobb, (n, n, n), (-1, -1, -1), (h, h, h),
                        [tuple(float(d) for d in o) for o in bcl.LATTICES[lattice].offsets])
    for got, ref in zip(v.planes, want, strict=True):
        np.testing.assert_allclose(got, ref, atol=1e-6)
    twin = {"bcc": bcl.datasets.marschner_lobb(n), "cc": bcl.datasets.marschner_lobb_cc(n)}
    if lattice in twin:   # the BCC and CC datasets as they were
        assert all(np.array_equal(p, q) for p, q in zip(v.planes, twin[lattice].planes))


def test_marschner_lobb_refuses_an_unknown_lattice():
    with pytest.raises(ValueError, match="unknown lattice 'hcp'; known lattices: cc, bcc, fcc"):
        bcl.datasets.marschner_lobb(8, lattice="hcp")

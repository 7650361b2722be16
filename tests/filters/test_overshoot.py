"""Filter.overshoot is the tight bound on how far a filter's value leaves the range of the
samples it reads, per parameter value: for the FCC cosine-weighted filters max(0, (3 lam -
1) / 4), for every other filter 0. Brute force in numpy on the float64 references
(support/references.py): the worst case over sample values at a position is the sum of the
negative parts of its per-sample weights (the value is linear in the samples, the weights
sum to 1), measured as the reference's response to each sample alone; over a grid of
positions that holds the cosines' extremes it is the bound, and a volume with one coset at
one end of the range and the others at the other reaches it. No program builds."""
import itertools

import numpy as np
import pytest

import bcl
from bcl.filters.registry import get_filter
from support.references import fcc_cosine_weights, reference

LAMS = [0.2, 1 / 3, 0.5, 0.75, 1.0]
COSINE_WEIGHTED = ["fcc-cwb-linear", "fcc-cwb-cubic"]
# every filter's own value is reproduced within float64 rounding of a few terms
ATOL = 1e-12


def test_the_weights_worst_case_over_positions_and_cosets_is_the_bound():
    """W_s from the references' weights on a 1/16 grid of the cell (it holds r_i = 1/2, every
    cosine at -1); the value from coset values F_s in [0, 1] is extreme at a corner of that
    cube (it is linear in each), so the worst over the 16 corners and all positions is how
    far it leaves [0, 1]."""
    grid = np.arange(16) / 16
    r = np.stack(np.meshgrid(grid, grid, grid, indexing="ij"), -1).reshape(-1, 3)
    corners = np.array(list(itertools.product((0.0, 1.0), repeat=4)))    # (16, 4)
    for lam in LAMS:
        w = np.stack(fcc_cosine_weights(r, lam), axis=1)                   # (N, 4)
        np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=ATOL)
        values = w @ corners.T
        worst = max(values.max() - 1.0, -values.min())
        for name in COSINE_WEIGHTED:
            bound = bcl.FILTERS[name].with_params(lam=lam).overshoot
            assert worst == pytest.approx(bound, abs=ATOL), (name, lam)


@pytest.mark.parametrize("lam", [0.3, 0.75, 1.0])
def test_each_samples_weight_through_the_reference_gives_the_bound(lam):
    """The reference's value of a volume holding 1 at one sample and 0 elsewhere is that
    sample's weight; at each position the negative weights' sum is the most the value can
    exceed the samples' maximum (samples at 0 where their weight is negative, 1 elsewhere).
    fcc-cwb-linear: the cubic one's reference takes ~45 ms a call, 11 s for the 256 samples
    (its cosets' B-splines are convex combinations too: tests/rendering/test_skipping.py)."""
    name = "fcc-cwb-linear"
    n = 4   # per coset and axis: the middle cell and a sample beyond it on each side
    shape = (n, n, n)
    grid = 1.0 + np.arange(4) / 4    # the middle cell, r_i = 1.5 among them
    r = np.stack(np.meshgrid(grid, grid, grid, indexing="ij"), -1).reshape(-1, 3)
    spec = f"{name}:lam={lam}"
    weights = []
    for coset in range(4):
        for index in np.ndindex(shape):
            planes = [np.zeros(shape) for _ in range(4)]
            planes[coset][index] = 1.0
            weights.append(reference(spec, bcl.FCCVolume(*planes), r))
    weights = np.stack(weights, axis=1)
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, atol=ATOL)
    worst = np.maximum(-weights, 0.0).sum(axis=1).max()
    assert worst == pytest.approx(get_filter(spec).overshoot, abs=ATOL)


@pytest.mark.parametrize("name", COSINE_WEIGHTED)
@pytest.mark.parametrize("lam", LAMS)
def test_one_coset_against_the_others_reaches_it_on_both_sides(name, lam):
    """Coset 0 at lo, the rest at hi (and the other way round): at the centres of coset 0's
    cells, r = (1/2, 1/2, 1/2) + k, the value is hi + overshoot (hi - lo) (lo - overshoot
    (hi - lo)); at random positions never beyond."""
    lo, hi = -2.0, 3.0
    shape = (6, 6, 6)
    bound = get_filter(f"{name}:lam={lam}").overshoot
    peak = np.array([[2.5, 2.5, 2.5], [3.5, 2.5, 3.5]])
    rng = np.random.default_rng(1)
    anywhere = rng.uniform(0.0, 5.0, size=(500, 3))
    for one, rest, end, sign in ((lo, hi, hi, 1.0), (hi, lo, lo, -1.0)):
        vol = bcl.FCCVolume(np.full(shape, one), *(np.full(shape, rest),) * 3)
        at_peak = reference(f"{name}:lam={lam}", vol, peak)
        # every cosine -1 for coset 0: W_0 = (1 - 3 lam) / 4, the rest share 1 - W_0
        np.testing.assert_allclose(at_peak, end - sign * (1 - 3 * lam) / 4 * (hi - lo),
                                   atol=ATOL)
        beyond = sign * (at_peak - end)   # how far past the samples' range
        if lam > 1 / 3:
            np.testing.assert_allclose(beyond, bound * (hi - lo), atol=ATOL)
        else:
            assert bound == 0.0 and np.all(beyond <= ATOL)
        values = reference(f"{name}:lam={lam}", vol, anywhere)
        assert np.all(values <= hi + bound * (hi - lo) + ATOL)
        assert np.all(values >= lo - bound * (hi - lo) - ATOL)


def test_every_other_filter_stays_within_its_samples():
    assert {n for n, f in bcl.FILTERS.items() if f.overshoot} == set(COSINE_WEIGHTED)

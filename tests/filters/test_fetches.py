"""The fetch counter: texture reads per evaluation equal the paper's Table 1 on images; on
buffers the tricubic filters read 64 nearest samples per coset instead of 8 linear fetches."""
import numpy as np
import pytest

import bcl
from support.coverage import filter_storage_cases, tiered
from support.references import FETCHES as PAPER_TABLE_1
from support.references import buffer_reads
from support.volumes import random_fcc


def test_every_filter_has_an_expected_count():
    assert set(PAPER_TABLE_1) == set(bcl.FILTERS)


# every filter on images (the paper's texture fetches) and one per storage path on buffers
# in the first tier; the other buffer cases in the second
FIRST = set(filter_storage_cases(list(PAPER_TABLE_1), everywhere="image"))


@pytest.mark.parametrize("name, storage", tiered(
    [(n, s) for n in PAPER_TABLE_1 for s in ("image", "buffer")], lambda c: c in FIRST))
def test_fetch_counts_match_the_paper_on_images_and_the_reads_on_buffers(name, volume, device,
                                                                         storage):
    vol = {"bcc": volume, "cc": bcl.CCVolume(volume.a), "fcc": random_fcc()}[
        bcl.FILTERS[name].lattice]
    pts = np.random.default_rng(7).uniform(-1, 8, size=(500, 3))
    counts = bcl.count_fetches(vol, pts, name, device=device, storage=storage)
    assert counts.shape == (500,)
    lattice = bcl.FILTERS[name].lattice
    expected = PAPER_TABLE_1[name] if storage == "image" else buffer_reads(name, lattice)
    assert np.all(counts == expected)
    assert bcl.FILTERS[name].fetches == PAPER_TABLE_1[name]


def test_counting_build_gives_the_same_values(volume, device, storage):
    pts = np.random.default_rng(8).uniform(0, 6, size=(200, 3))
    plain = bcl.sample(volume, pts, "dc-linear", device=device, storage=storage)
    from bcl.filters.registry import get_filter
    from bcl.filters.sampling import check_points, run_filter
    counted, _ = run_filter(volume, check_points(pts), get_filter("dc-linear"), device, storage,
                            count_fetches=True)
    np.testing.assert_array_equal(plain, counted)


@pytest.mark.parametrize("name, storage", [("bspline-cubic", "buffer"), ("cc-tricubic", "buffer"),
                                           ("bspline-cubic", "image")])
def test_the_fetch_only_bound_reads_what_its_filter_reads(name, volume, device, storage):
    """The benchmark's bound (fetch_only) counts its filter's reads on each storage: on
    buffers a tricubic filter's 64 nearest samples per coset, not 8 linear fetches."""
    from bcl.filters.registry import fetch_only, get_filter
    from bcl.filters.sampling import check_points, run_filter
    vol = volume if bcl.FILTERS[name].lattice == "bcc" else bcl.CCVolume(volume.a)
    pts = check_points(np.random.default_rng(9).uniform(0, 6, size=(100, 3)))
    _, counts = run_filter(vol, pts, fetch_only(get_filter(name)), device, storage,
                           count_fetches=True)
    lattice = bcl.FILTERS[name].lattice
    assert np.all(counts == (PAPER_TABLE_1[name] if storage == "image"
                             else buffer_reads(name, lattice)))

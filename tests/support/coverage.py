"""Which filters stand for the others where a test's subject is not the filter itself.

A program build takes seconds on a two-core CPU, so a grid of every filter x mode x storage
costs minutes; what differs between filters in a storage is how it lays out and fetches the
samples (`Filter.image_layout`, `Filter.fetch_kind`), which cl/storage/*.h implements once
per pair. A test over every filter on one storage therefore covers the other storage with
one filter per (layout, fetch kind) pair: every storage code path is still built and run.
"""
import pytest

from bcl.filters.registry import FILTERS

# the second tier (tests/conftest.py): run with --full, and by CI after the first
FULL = pytest.mark.full
# the filters that stand for the others in the first tier's grids over filters and modes:
# the paper's nearest-fetch box spline, its two-fetch one, a cubic B-spline (the widest
# reach, linear fetches) and the generated piece table of the largest box spline
REPRESENTATIVE = ("box-nearest", "box-linear", "bspline-cubic", "box-quintic")


def first_per(names, key) -> list[str]:
    """The first of `names` for each value of key(filter) among them, in their order."""
    firsts: dict = {}
    for name in names:
        firsts.setdefault(key(FILTERS[name]), name)
    return list(firsts.values())


def one_per_storage_path(names) -> list[str]:
    """The first of `names` for each (image layout, fetch kind) pair among them."""
    return first_per(names, lambda f: (f.image_layout, f.fetch_kind))


def filter_storage_cases(names, everywhere: str = "buffer") -> list[tuple[str, str]]:
    """(filter, storage): every filter on `everywhere`, and the other storage for one
    filter per storage path."""
    other = "image" if everywhere == "buffer" else "buffer"
    return ([(n, everywhere) for n in names]
            + [(n, other) for n in one_per_storage_path(names)])


def one_per_reach(names) -> list[str]:
    """The first of `names` for each `Filter.reach` among them: what the skipping grid grows
    its blocks by, the one thing about a filter that skipping depends on."""
    return first_per(names, lambda f: f.reach)


def tiered(cases, first) -> list:
    """`cases` (values or tuples for parametrize) with those for which `first(case)` is
    false marked FULL: the first tier keeps the others."""
    return [case if first(case) else pytest.param(*(case if isinstance(case, tuple)
                                                   else (case,)), marks=FULL)
            for case in cases]

"""Every numeric option of every command takes negative values (`--window -600,1600`): a CT
in Hounsfield units needs them, and plain argparse reads such values as unknown options."""
import argparse

import numpy as np
import pytest

from bcl.cli import args as shared
from bcl.cli.main import parser

# a negative value for each numeric argument type, and the numbers it holds (read here with
# numpy, not by the types under test)
NEGATIVE = {float: "-1e3", int: "-7", shared.pair: "-600,1600",
            shared.triple: "-10.5,-20,-0.25", shared.control_points: "-600:0,300:0.8,-.5:1",
            shared.shape: "-4x5x6", shared.size: "-64x64", shared.degrees: "-90"}
POSITIONAL = "volume.bcc.zarr"


def numbers(text: str) -> list[float]:
    return [float(v) for v in np.char.split(np.array(text.replace("x", ",").replace(":", ",")),
                                            ",").item()]


def numeric_options():
    """(command, option, type) for every option whose type reads numbers."""
    sub = next(a for a in parser()._actions if isinstance(a, argparse._SubParsersAction))
    for command, p in sub.choices.items():
        for action in p._actions:
            if action.option_strings and action.type in NEGATIVE:
                yield command, p, action


OPTIONS = list(numeric_options())


def positionals(p: argparse.ArgumentParser) -> list[str]:
    return [POSITIONAL for a in p._actions if not a.option_strings and a.nargs is None]


def test_the_walk_finds_the_options_ct_users_need():
    found = {(c, a.option_strings[0]) for c, _, a in OPTIONS}
    assert {("render", "--window"), ("render", "--opacity"), ("render", "--tf-range"),
            ("render", "--iso"), ("render", "--azimuth"), ("render", "--elevation"),
            ("convert", "--origin")} <= found


@pytest.mark.parametrize("command, p, action", OPTIONS,
                         ids=[f"{c} {a.option_strings[0]}" for c, _, a in OPTIONS])
@pytest.mark.parametrize("joined", [False, True], ids=["space", "equals"])
def test_negative_values_parse(command, p, action, joined, capsys):
    text = NEGATIVE[action.type]
    opt = action.option_strings[0]
    given = [f"{opt}={text}"] if joined else [opt, text]
    try:
        ns = parser().parse_args([command, *positionals(p), *given])
    except SystemExit:
        err = capsys.readouterr().err
        # refused by the option's own type (sizes and shapes are positive), never read as
        # an option
        assert "expected one argument" not in err and "unrecognized" not in err, err
        assert action.type in (shared.shape, shared.size), err
        return
    value = np.ravel(np.asarray(getattr(ns, action.dest), dtype=float))
    assert value.tolist() == numbers(text)

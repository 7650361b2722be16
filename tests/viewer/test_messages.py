"""The protocol's checks: every hostile or malformed message is a BadMessage, never a crash."""
import json

import pytest

from bcl.viewer.messages import MAX_MESSAGE_BYTES, BadMessage, parse

HOSTILE = [
    b"\x00binary",                                   # binary
    "not json",
    "[1, 2]",                                        # not an object
    '{"type": "set", "iso": NaN}',                   # NaN, Infinity
    '{"type": "set", "iso": Infinity}',
    '{"type": "set", "iso": "0.5"}',                 # wrong types
    '{"type": "set", "iso": true}',
    '{"type": "set", "size": [100000, 100000]}',     # huge sizes
    '{"type": "set", "size": [512]}',
    '{"type": "set", "size": [512.5, 512]}',
    '{"type": "set", "step": -1}',
    '{"type": "set", "params": {"lam": [1]}}',
    '{"type": "set", "colour": "red"}',              # unknown keys
    '{"type": "set", "window": [0.5, 0]}',           # a window of zero width
    '{"type": "set", "window": [0.5]}',
    '{"type": "set", "tf": 3}',
    '{"type": "set", "panes": "box-linear"}',
    '{"type": "set", "panes": ["box-linear", 1]}',
    json.dumps({"type": "set", "panes": ["box-linear"] * 5}),
    '{"type": "launch"}',                            # unknown type
    '{"iso": 0.5}',                                  # no type
    '{"type": "orbit", "dx": 1}',                    # missing field
    '{"type": "orbit", "dx": 1e300, "dy": 0}',       # out of range
    '{"type": "render", "id": -1}',
    '{"type": "render", "id": 1e400}',
    '{"type": "set", "iso": ' + "9" * 5000 + "}",    # an integer Python refuses to parse
    "[" * 3000 + "]" * 3000,                         # deep nesting
    json.dumps({"type": "set", "filter": "x" * (MAX_MESSAGE_BYTES + 1)}),   # too long
]


@pytest.mark.parametrize("data", HOSTILE, ids=range(len(HOSTILE)))
def test_hostile_messages_are_refused_with_a_reason(data):
    with pytest.raises(BadMessage) as err:
        parse(data)
    assert str(err.value)


def test_a_good_message_is_parsed_to_checked_fields():
    msg = parse('{"type": "set", "iso": 1, "size": [320, 240], "step": null, "id": 7}')
    assert (msg.type, msg.id) == ("set", 7)
    assert msg.fields == {"iso": 1.0, "size": (320, 240), "step": None}

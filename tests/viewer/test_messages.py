"""The protocol's checks: every hostile or malformed message is a BadMessage, never a crash
(listed cases, and hypothesis over any JSON value in every field)."""
import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import bcl
from bcl.viewer.core import Viewer
from bcl.viewer.messages import (
    MAX_MESSAGE_BYTES,
    MAX_TF_BYTES,
    SCHEMAS,
    BadMessage,
    fields,
    parse,
)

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


# any JSON value: integers well past float's range, floats with NaN and infinities (which
# json.dumps writes as NaN / Infinity), deep lists and objects
JSON = st.recursive(
    st.none() | st.booleans() | st.integers(-10**400, 10**400) | st.floats() | st.text(),
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(st.text(), inner, max_size=5),
    max_leaves=20)
FIELDS = [(kind, key) for kind in SCHEMAS for key in fields(kind)] + [
    ("render", "type"), ("render", "id")]


def parsed_or_refused(data: str):
    """`parse(data)`'s Message, or None where it was refused; any other exception fails."""
    try:
        return parse(data)
    except BadMessage as exc:
        assert str(exc) and "\n" not in str(exc)
        return None


@pytest.fixture(scope="module")
def session():
    return Viewer(bcl.datasets.marschner_lobb(8), label="ML 8").session()


@pytest.mark.parametrize("kind, key", FIELDS, ids=[f"{k}.{f}" for k, f in FIELDS])
@settings(max_examples=30, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(value=JSON, others=st.dictionaries(st.sampled_from(["dx", "dy", "delta"]), JSON))
def test_any_json_in_any_field_is_a_message_or_a_bad_message(session, kind, key, value,
                                                             others):
    """Every field of every type (and `type`, `id`) given any JSON value: parse refuses with
    BadMessage or gives a Message that the core applies or refuses with BadMessage."""
    msg = parsed_or_refused(json.dumps({"type": kind, **others, key: value}))
    if msg is not None:
        try:
            session.handle(msg)
        except BadMessage as exc:
            assert str(exc) and "\n" not in str(exc)


@pytest.mark.parametrize("value", [10**400, -10**400, 2**64], ids=["1e400", "-1e400", "2^64"])
def test_a_whole_number_setting_beyond_float_s_range_is_refused(value):
    """An integer past float's range for a whole-number setting (refine_steps) is one line
    naming the range (it raised OverflowError in the range check: found by the test above)."""
    with pytest.raises(BadMessage) as err:
        parse(json.dumps({"type": "set", "refine_steps": value}))
    assert "refine_steps" in str(err.value) and "\n" not in str(err.value)


@settings(max_examples=200, deadline=None)
@given(JSON)
def test_any_json_message_is_parsed_or_refused(data):
    parsed_or_refused(json.dumps(data))


@pytest.mark.parametrize("kind", [["set"], {"set": 1}, 1, None, True])
def test_a_type_that_is_not_a_string_is_refused(kind):
    with pytest.raises(BadMessage, match="unknown message type"):
        parse(json.dumps({"type": kind}))


def _load_tf(text):
    return json.dumps({"type": "load_tf", "text": text})


GOOD_TF = {"colormap": "gray", "opacity": [[0, 0], [1, 1]], "value_range": [0, 1]}


@pytest.mark.parametrize("text, why", [
    ("not json", "transfer function is not JSON"),
    ('{"colormap": "gray", "opacity": [[0, NaN]]}', "not a number this protocol accepts"),
    ("[" * 100 + "]" * 100, "nests 100 levels deep"),
    (json.dumps({**GOOD_TF, "pad": " " * MAX_TF_BYTES}), "larger than 256 KiB"),
    (json.dumps({**GOOD_TF, "colour": 1}), "unknown transfer function keys"),
    (json.dumps([GOOD_TF]), "holds one JSON object"),
])
def test_a_bad_transfer_function_file_is_refused_in_one_line(text, why):
    with pytest.raises(BadMessage, match=why) as err:
        parse(_load_tf(text))
    assert "\n" not in str(err.value)


def test_a_transfer_function_file_may_be_larger_than_other_messages():
    text = json.dumps({**GOOD_TF, "samples": 256}, indent=MAX_MESSAGE_BYTES // 10)
    assert len(_load_tf(text)) > MAX_MESSAGE_BYTES
    msg = parse(_load_tf(text))
    assert json.loads(msg.fields["text"]) == {**GOOD_TF, "samples": 256}
    with pytest.raises(BadMessage, match="'set' message of"):
        parse(json.dumps({"type": "set", "filter": "x" * MAX_MESSAGE_BYTES}))

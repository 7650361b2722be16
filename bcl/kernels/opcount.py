"""Arithmetic cost per evaluation, counted in a filter's OpenCL source (the report's Table 1).

The count is static and device-independent: every operator and built-in call in the filter
function, with the helpers of common.h it calls expanded in place (a helper called twice
counts twice). Texture lookups (bcl_fetch_*, bcl_edge_*) are counted apart, as lookups; the
arithmetic inside them (the address of a fetch) belongs to the storage, not the filter.
A vector operation (float3) counts once, as on hardware with vector ALUs; compilers may
fold or fuse some of these, so the numbers rank the filters, they do not time them.
A `for` loop with integer-literal bounds (`for (int j = A; j < B; ++j)`) counts its body
B - A times and its control not at all (constant trip counts unroll); any other loop raises
a ValueError rather than give a count that is off by its trip count.
"""
from __future__ import annotations

import re
from collections import Counter
from functools import cache
from typing import Protocol


class CountedPart(Protocol):
    """What the count reads of a filter: its function, its source and shared helpers."""

    function: str
    source: str
    includes: tuple[str, ...]

ARITHMETIC = {"+", "-", "*", "/", "%", "+=", "-=", "*=", "/="}
COMPARISON = {"<", ">", "<=", ">=", "==", "!=", "&&", "||", "!", "?"}
BUILTINS = {"fabs", "floor", "ceil", "round", "fmin", "fmax", "min", "max", "mix", "select",
            "clamp", "sqrt", "rsqrt", "hypot", "sin", "cos", "fma", "mad", "abs", "sign"}
LOOKUP_PREFIXES = ("bcl_fetch_", "bcl_edge_")
KINDS = ("arithmetic", "comparison", "builtin", "conversion")

_TOKEN = re.compile(r"\d+\.\d*f?|\.\d+f?|\d+f?|\w+|&&|\|\||[<>=!+\-*/]=|\+\+|--|[^\s\w]")
_FUNCTION = re.compile(r"(?:inline\s+)?\w+\s+(\w+)\s*\(([^)]*)\)\s*\{")


def _strip(source: str) -> str:
    """The source without comments and preprocessor lines."""
    source = re.sub(r"/\*.*?\*/", " ", source, flags=re.S)
    source = re.sub(r"//[^\n]*", " ", source)
    return "\n".join(line for line in source.splitlines() if not line.lstrip().startswith("#"))


KEYWORDS = {"if", "for", "while", "do", "switch", "return", "else"}


def functions(source: str) -> dict[str, list[str]]:
    """Function name -> the tokens of its body, for every function defined in `source`."""
    text = _strip(source)
    found = {}
    for m in _FUNCTION.finditer(text):
        if m.group(1) in KEYWORDS:
            continue
        depth, i = 1, m.end()
        while depth and i < len(text):
            depth += {"{": 1, "}": -1}.get(text[i], 0)
            i += 1
        found[m.group(1)] = _TOKEN.findall(text[m.end():i - 1])
    return found


def _closing(tokens: list[str], i: int) -> int:
    """Index of the bracket closing the one at tokens[i]."""
    pair = {"(": ")", "{": "}", "[": "]"}[tokens[i]]
    depth = 0
    for j in range(i, len(tokens)):
        depth += (tokens[j] == tokens[i]) - (tokens[j] == pair)
        if depth == 0:
            return j
    raise ValueError(f"unbalanced {tokens[i]!r}")


def _loop(tokens: list[str], i: int) -> tuple[int, list[str], int]:
    """The `for` loop at tokens[i]: (trip count, body tokens, index after the loop)."""
    close = _closing(tokens, i + 1)
    head = tokens[i + 2:close]
    m = re.fullmatch(r"int (\w+) = (\d+) ; (\w+) < (\d+) ; (?:\+\+ (\w+)|(\w+) \+\+)",
                     " ".join(head))
    if not m or not m.group(1) == m.group(3) == (m.group(5) or m.group(6)):
        raise ValueError(f"cannot count the loop 'for ({' '.join(head)})': only "
                         f"'for (int j = A; j < B; ++j)' with integer literals has a known count")
    start = close + 1
    if tokens[start] == "{":
        end = _closing(tokens, start)
        return int(m.group(4)) - int(m.group(2)), tokens[start + 1:end], end + 1
    end, depth = start, 0
    while depth or tokens[end] != ";":
        depth += (tokens[end] in "([{") - (tokens[end] in ")]}")
        end += 1
    return int(m.group(4)) - int(m.group(2)), tokens[start:end + 1], end + 1


def count_tokens(tokens: list[str], helpers: dict[str, list[str]], _stack: tuple = ()) -> Counter:
    """Operations in a token list, with calls to `helpers` expanded, loops multiplied out,
    lookups apart."""
    counts: Counter = Counter()
    i = 0
    while i < len(tokens):
        tok = tokens[i]
        calls = i + 1 < len(tokens) and tokens[i + 1] == "("
        if tok == "for" and calls:
            trip, body, i = _loop(tokens, i)
            for kind, n in count_tokens(body, helpers, _stack).items():
                counts[kind] += trip * n
            continue
        if tok in ("while", "do"):
            raise ValueError(f"cannot count a '{tok}' loop: its trip count is not known")
        i += 1
        if tok in ARITHMETIC:
            counts["arithmetic"] += 1
        elif tok in COMPARISON:
            counts["comparison"] += 1
        elif calls and tok.startswith(LOOKUP_PREFIXES):
            counts["lookups"] += 1
        elif calls and tok in helpers and tok not in _stack:
            counts += count_tokens(helpers[tok], helpers, _stack + (tok,))
        elif calls and tok in BUILTINS:
            counts["builtin"] += 1
        elif calls and tok.startswith("convert_"):
            counts["conversion"] += 1
    return counts


@cache
def operation_counts(f: CountedPart) -> dict[str, int]:
    """{'arithmetic', 'comparison', 'builtin', 'conversion', 'total', 'lookups'} for filter f:
    its source's operations per evaluation (see the module docstring for the rules)."""
    from .programs import read_source  # lazily: it loads pyopencl

    helpers = {}
    for name in ("common.h", *f.includes):
        helpers.update(functions(read_source(name)))
    own = functions(read_source(f.source))
    if f.entry not in own:
        raise ValueError(f"{f.source} defines no function {f.entry!r}")
    counts = count_tokens(own[f.entry], {**helpers, **own})
    out = {k: int(counts[k]) for k in KINDS}
    out["total"] = sum(out.values())
    out["lookups"] = int(counts["lookups"])
    return out

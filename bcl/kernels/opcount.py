"""Arithmetic cost per evaluation, counted in a filter's OpenCL source (the report's Table 1).

The count is static and device-independent: every operator and built-in call in the filter
function, with the helpers of common.h it calls expanded in place (a helper called twice
counts twice). Texture lookups (bcl_fetch_*, bcl_edge_*) are counted apart, as lookups; the
arithmetic inside them (the address of a fetch) belongs to the storage, not the filter.
A vector operation (float3) counts once, as on hardware with vector ALUs; compilers may
fold or fuse some of these, so the numbers rank the filters, they do not time them.
"""
from __future__ import annotations

import re
from collections import Counter
from functools import cache

from ..filters.registry import Filter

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


def functions(source: str) -> dict[str, list[str]]:
    """Function name -> the tokens of its body, for every function defined in `source`."""
    text = _strip(source)
    found = {}
    for m in _FUNCTION.finditer(text):
        depth, i = 1, m.end()
        while depth and i < len(text):
            depth += {"{": 1, "}": -1}.get(text[i], 0)
            i += 1
        found[m.group(1)] = _TOKEN.findall(text[m.end():i - 1])
    return found


def count_tokens(tokens: list[str], helpers: dict[str, list[str]], _stack: tuple = ()) -> Counter:
    """Operations in a token list, with calls to `helpers` expanded, lookups apart."""
    counts: Counter = Counter()
    for i, tok in enumerate(tokens):
        calls = i + 1 < len(tokens) and tokens[i + 1] == "("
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
def operation_counts(f: Filter) -> dict[str, int]:
    """{'arithmetic', 'comparison', 'builtin', 'conversion', 'total', 'lookups'} for filter f:
    its source's operations per evaluation (see the module docstring for the rules)."""
    from .programs import read_source

    helpers = {}
    for name in ("common.h", *f.includes):
        helpers.update(functions(read_source(name)))
    own = functions(read_source(f.source))
    if f.function not in own:
        raise ValueError(f"{f.source} defines no function {f.function!r}")
    counts = count_tokens(own[f.function], {**helpers, **own})
    out = {k: int(counts[k]) for k in KINDS}
    out["total"] = sum(out.values())
    out["lookups"] = int(counts["lookups"])
    return out

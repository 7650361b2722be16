"""The layer rule of docs/architecture.md holds: each layer imports only the layers above it.

Modelled on import-linter's layers contract, but read from the document itself, so the table
and the rule cannot disagree: the table's rows are the layers, top first, and its Python
column names each layer's modules. Every import counts, at module level and inside functions
(bcl imports heavy modules lazily) and under `TYPE_CHECKING`; `bcl/__init__.py` is the public
API, which re-exports every layer, and stands outside the stack.
"""
import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "bcl"
ARCHITECTURE = ROOT / "docs" / "architecture.md"
FACADE = "bcl"   # the package's own __init__: the public API over all layers


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def layer_table() -> list[tuple[str, list[str]]]:
    """The table's rows, top first: (layer, the modules its Python column names).

    A cell opens with its folder (`lattice/`:) and lists that folder's modules (`volume.py`),
    or lists modules of `bcl/` itself (`device.py`); any backticked name ending in `.py` is a
    module, so descriptions in parentheses name none.
    """
    rows = []
    for line in ARCHITECTURE.read_text().splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if len(cells) < 2 or cells[0] in ("layer", "") or set(cells[0]) <= set("-:"):
            continue
        opening = re.match(r"`([\w/]+/)`:", cells[1])
        folder = opening.group(1) if opening else ""
        modules = ["bcl." + folder.strip("/").replace("/", ".")] if folder else []
        modules += ["bcl." + (folder + name)[:-3].replace("/", ".")
                    for name in re.findall(r"`([\w/]+\.py)`", cells[1])]
        rows.append((cells[0], modules))
    return rows


def layer_of(module: str, table) -> int | None:
    """The index of the layer that holds `module` (a folder's row holds its submodules)."""
    best = None
    for index, (_, modules) in enumerate(table):
        for home in modules:
            if module == home or module.startswith(home + "."):
                if best is None or len(home) > len(best[1]):
                    best = (index, home)
    return None if best is None else best[0]


def imports_of(path: Path) -> list[tuple[int, str]]:
    """Every bcl module `path` imports, with its line, relative imports resolved."""
    module = _module_name(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            # `from . import x` may name a submodule: count each as its own import
            found += [(node.lineno, f"{target}.{alias.name}") for alias in node.names]
    return [(line, name) for line, name in found if name == "bcl" or name.startswith("bcl.")]


def _modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def test_the_table_lists_every_module():
    table = layer_table()
    listed = {m for _, modules in table for m in modules}
    missing = [_module_name(p) for p in _modules()
               if p.name not in ("__init__.py", "__main__.py") and _module_name(p) not in listed]
    assert not missing, f"modules missing from docs/architecture.md's table: {missing}"
    unknown = sorted(m for m in listed
                     if not (ROOT / (m.replace(".", "/") + ".py")).exists()
                     and not (ROOT / m.replace(".", "/")).is_dir())
    assert not unknown, f"docs/architecture.md's table names modules that do not exist: {unknown}"


def test_each_layer_imports_only_the_layers_above_it():
    table = layer_table()
    assert len(table) >= 5, "docs/architecture.md's layer table was not found"
    violations = []
    for path in _modules():
        module = _module_name(path)
        if module == FACADE:
            continue
        own = layer_of(module, table)
        assert own is not None, f"{module} is in no layer of docs/architecture.md"
        for line, target in imports_of(path):
            other = layer_of(target, table)
            if other is not None and other > own:
                violations.append(f"{path.relative_to(ROOT)}:{line}: {table[own][0]} imports "
                                  f"{target} ({table[other][0]}, below it)")
    assert not violations, "imports against the layer order:\n" + "\n".join(violations)


def test_the_reader_catches_an_import_inside_a_function(tmp_path):
    """The rule is only as good as the reader: a lazy relative import must be seen."""
    source = tmp_path / "bcl" / "lattice" / "probe.py"
    source.parent.mkdir(parents=True)
    source.write_text("def f():\n    from ..rendering import renderer\n"
                      "    from ..files.bccfile import load\n")
    global ROOT
    saved, ROOT = ROOT, tmp_path
    try:
        assert imports_of(source) == [(2, "bcl.rendering.renderer"),
                                      (3, "bcl.files.bccfile.load")]
    finally:
        ROOT = saved

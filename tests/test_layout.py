"""The package's layout keeps its rules (docs/architecture.md): each module sits in one
layer and imports only its own layer and those below; no import circles; no module
takes another's private names; only the CLI parses arguments; no module over 600
lines, no function over 80 unless its docstring says why ("One function because");
every module imports and every name in an ``__all__`` exists."""

import ast
import importlib
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "evohum"

#: Layers, lowest first. A module is in the layer of its longest matching prefix.
LAYERS = [
    ("foundation", ("evohum._version", "evohum._core", "evohum.options", "evohum.fileio")),
    ("parallel", ("evohum.parallel",)),
    ("search", ("evohum.search",)),
    ("physics", ("evohum.physics",)),
    ("tasks", ("evohum.tasks",)),
    ("viz", ("evohum.viz",)),
    ("run", ("evohum.run",)),
    ("analysis", ("evohum.analysis", "evohum.diagnostics")),
    ("fuzz", ("evohum.fuzz",)),
    ("cli", ("evohum.cli", "evohum.fuzz.__main__", "evohum.__main__", "evohum.experiment", "evohum.replay", "evohum.robustness",
             "evohum.study", "evohum.claims", "evohum.bench", "evohum.accuracy")),
    ("public API", ("evohum",)),
]
#: The compiled core (the lowest layer, no Python source to walk).
COMPILED = {"evohum._core"}
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 80
WHY_LONG = "One function because"


def _modules() -> dict[str, Path]:
    mods = {}
    for path in PACKAGE.rglob("*.py"):
        name = ".".join(("evohum", *path.relative_to(PACKAGE).with_suffix("").parts))
        mods[name.removesuffix(".__init__")] = path
    return mods


MODULES = _modules()


def layer(module: str) -> int:
    best = max(((i, p) for i, (_, prefixes) in enumerate(LAYERS) for p in prefixes
                if module == p or module.startswith(p + ".")), key=lambda ip: len(ip[1]))
    return best[0]


def _imports(module: str, path: Path):
    """(imported module, imported name or None, line) for every import, lazy ones too."""
    is_pkg = path.name == "__init__.py"
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, None, node.lineno
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = module.split(".") if is_pkg else module.split(".")[:-1]
                parts = parts[: len(parts) - (node.level - 1)]
                base = ".".join(parts + ([node.module] if node.module else []))
            for a in node.names:
                yield base, a.name, node.lineno


def _edges():
    for module, path in MODULES.items():
        for target, name, line in _imports(module, path):
            full = f"{target}.{name}" if name else target
            if not target.startswith("evohum") or full in COMPILED or target in COMPILED:
                continue
            dep = full if full in MODULES else target
            while dep not in MODULES and "." in dep:
                dep = dep.rsplit(".", 1)[0]
            if dep != module:
                yield module, dep, name, full, line


def test_the_layer_table_covers_every_module():
    assert all(layer(m) is not None for m in MODULES)
    assert len(MODULES) > 40


def test_layers_import_only_downward():
    upward = [f"{m} (layer {LAYERS[layer(m)][0]}) imports {d} (layer {LAYERS[layer(d)][0]}), line {line}"
              for m, d, _, _, line in _edges() if layer(d) > layer(m)]
    assert upward == []


def test_search_and_physics_never_import_tasks_runs_analysis_or_the_cli():
    high = {i for i, (name, _) in enumerate(LAYERS) if name in ("tasks", "viz", "run", "analysis", "cli", "public API")}
    bad = [(m, d) for m, d, *_ in _edges() if LAYERS[layer(m)][0] in ("search", "physics", "parallel")
           and layer(d) in high]
    assert bad == []


def test_there_are_no_import_circles():
    graph = {m: set() for m in MODULES}
    for m, d, *_ in _edges():
        # a package's __init__ re-exporting its own modules is no circle
        if not d.startswith(m + "."):
            graph[m].add(d)
    seen, on_stack, circles = {}, [], []

    def visit(v):
        seen[v] = "open"
        on_stack.append(v)
        for w in graph[v]:
            if seen.get(w) == "open":
                circles.append(on_stack[on_stack.index(w):] + [w])
            elif w not in seen:
                visit(w)
        on_stack.pop()
        seen[v] = "done"

    for v in graph:
        if v not in seen:
            visit(v)
    assert circles == []


def test_no_module_imports_another_modules_private_names():
    private = [f"{m} takes {full} (line {line})" for m, d, name, full, line in _edges()
               if name and name.startswith("_") and not name.startswith("__") and full not in MODULES
               and not full.endswith("._core")]
    assert private == []


def test_only_the_cli_parses_arguments():
    parsers = [m for m, path in MODULES.items() if "ArgumentParser(" in path.read_text()
               and LAYERS[layer(m)][0] != "cli"]
    assert parsers == []


@pytest.mark.parametrize("module", sorted(MODULES))
def test_modules_and_functions_are_short_or_say_why(module):
    text = MODULES[module].read_text()
    assert text.count("\n") <= MAX_MODULE_LINES, f"{module}: {text.count(chr(10))} lines"
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = node.end_lineno - node.lineno + 1
            if length > MAX_FUNCTION_LINES:
                doc = ast.get_docstring(node) or ""
                assert WHY_LONG in doc, f"{module}.{node.name}: {length} lines and no '{WHY_LONG} ...' in its docstring"


def test_scripts_hold_only_shell_entry_points():
    scripts = Path(__file__).resolve().parents[1] / "scripts"
    assert sorted(p.name for p in scripts.iterdir() if p.suffix != ".sh") == []


@pytest.mark.parametrize("module", sorted(MODULES))
def test_every_module_imports_and_every_name_in_its_all_exists(module):
    """``from module import *`` works: importing has no side effect that fails (a
    ``__main__`` runs only under ``python -m``) and ``__all__`` names only what is there."""
    mod = importlib.import_module(module)
    names = getattr(mod, "__all__", [])
    assert len(set(names)) == len(names), f"{module}.__all__ names something twice"
    missing = [n for n in names if not hasattr(mod, n)]
    assert missing == [], f"{module}.__all__ names what it does not define"

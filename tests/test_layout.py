"""The package's layout keeps its rules (docs/architecture.md): each module sits in one
layer and imports only its own layer and those below; no import circles; no module
takes another's private names; only the CLI parses arguments; no module over 600
lines, no function over 80 unless its docstring says why ("One function because");
every module imports and every name in an ``__all__`` exists; every cross-reference
in a docstring or a docs page names an object that exists; only evohum.rundir names
a run directory's config.json, best.json and history.csv; no C++ source in cpp/ over
600 lines, no C++ function over 80, unless a ``// evohum-size: <reason>`` comment says
why (at the file's head for the file, directly above the function for a function)."""

import ast
import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "python" / "evohum"

#: Layers, lowest first. A module is in the layer of its longest matching prefix.
LAYERS = [
    ("foundation", ("evohum._version", "evohum._core", "evohum.options", "evohum.fileio", "evohum.rundir",
                    "evohum.encoding")),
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


def test_search_and_physics_do_not_know_each_other():
    """What both need of a genome (its representation) is evohum.encoding's, below both."""
    crossing = [f"{m} imports {d}, line {line}" for m, d, _, _, line in _edges()
                if {LAYERS[layer(m)][0], LAYERS[layer(d)][0]} == {"search", "physics"}]
    assert crossing == []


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


#: A dotted name of evohum's in prose (``evohum.physics.Simulator``, ``~evohum.fileio.X``);
#: not a path (``python/evohum/x.py``) nor a file name (``.evohum.lock``).
DOTTED = re.compile(r"(?<![\w./\-])~?(evohum(?:\.[A-Za-z_]\w*)+)")
#: A Sphinx-style role, whose target may be relative (``.local``, ``stop``, ``Box``).
ROLE = re.compile(r":(?:mod|class|func|meth|attr|data|exc|obj):`~?([^`<>]+)`")
#: Packages a docstring may name that the test environment need not have installed.
EXTERNAL = ("ray",)


def _documented_attribute(cls, attr: str) -> bool:
    """Whether the class docstring of ``cls`` lists ``attr`` as an instance attribute
    (a line ``attr: ...`` or ``a, attr: ...``, as :class:`evohum.physics.model.Model`'s)."""
    doc = getattr(cls, "__doc__", None) if isinstance(cls, type) else None
    return bool(doc and re.search(rf"(?m)^\s*(?:\w+, )*{re.escape(attr)}(?:, \w+)*:", doc))


def _resolves(name: str) -> bool:
    """Whether ``name`` is a module, or an attribute path below the longest importable
    module prefix of it (a dataclass field or an annotated attribute counts)."""
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attr in parts[i:]:
            if obj is not None and hasattr(obj, attr):
                obj = getattr(obj, attr)
            elif obj is not None and (attr in getattr(obj, "__dataclass_fields__", {})
                                      or attr in getattr(obj, "__annotations__", {})
                                      or _documented_attribute(obj, attr)):
                obj = None  # a field without a class-level value: nothing below it to check
            else:
                return False
        return True
    return False


def _docstrings(module: str, path: Path):
    """(where, docstring, the enclosing classes' dotted names) of every module, class and
    function docstring, and of every string that follows an assignment (an attribute's)."""
    def walk(node, where, classes):
        doc = ast.get_docstring(node, clean=False) if not isinstance(node, ast.Expr) else node.value.value
        if doc:
            yield where, doc, classes
        body = getattr(node, "body", [])
        for prev, child in zip([None, *body], body):
            if isinstance(child, ast.ClassDef):
                yield from walk(child, f"{where}.{child.name}", [*classes, f"{where}.{child.name}"])
            elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                yield from walk(child, f"{where}.{child.name}", classes)
            elif (isinstance(prev, (ast.Assign, ast.AnnAssign)) and isinstance(child, ast.Expr)
                  and isinstance(child.value, ast.Constant) and isinstance(child.value.value, str)):
                yield from walk(child, f"{where} (line {child.lineno})", classes)

    yield from walk(ast.parse(path.read_text()), module, [])


def _role_candidates(module: str, target: str, classes: list[str]) -> list[str]:
    """Where a role's ``target`` may point: relative to the module's package (a leading
    dot), or absolute, or in the module, or in one of the enclosing classes."""
    if target.startswith("."):
        package = module if MODULES[module].name == "__init__.py" else module.rsplit(".", 1)[0]
        return [package + target]
    return [target, f"{module}.{target}", *(f"{c}.{target}" for c in classes)]


def _unresolved_in_docstrings(module: str) -> list[str]:
    bad = []
    for where, doc, classes in _docstrings(module, MODULES[module]):
        for name in DOTTED.findall(doc):
            if not _resolves(name):
                bad.append(f"{where}: {name}")
        for target in ROLE.findall(doc):
            target = target.strip().removesuffix("()")
            if target.split(".")[0] in EXTERNAL or target.startswith("evohum."):
                continue  # evohum's dotted names are checked above
            if not any(_resolves(c) for c in _role_candidates(module, target, classes)):
                bad.append(f"{where}: {target}")
    return bad


@pytest.mark.parametrize("module", sorted(MODULES))
def test_every_cross_reference_in_a_docstring_resolves(module):
    """A docstring's ``evohum.x.y`` and its :mod:/:class:/:func:/:meth:/... roles name
    objects that exist, so a module moved in a restructure takes its references along."""
    assert _unresolved_in_docstrings(module) == []


def test_every_dotted_name_of_evohum_in_the_docs_pages_resolves():
    """The mkdocs pages under docs/ (``::: evohum.x`` directives and prose) name only
    what exists. (CHANGELOG.md names old modules on purpose and is not checked.)"""
    bad = [f"{page.relative_to(ROOT)}:{i}: {name}" for page in sorted((ROOT / "docs").rglob("*.md"))
           for i, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1)
           for name in DOTTED.findall(line) if not _resolves(name)]
    assert bad == []


CPP = ROOT / "cpp"
MAX_CPP_FILE_LINES = 600
MAX_CPP_FUNCTION_LINES = 80
#: The comment that lets a C++ file or function be longer, with its reason.
CPP_WHY_LONG = re.compile(r"^\s*//\s*evohum-size:\s*(\S.{10,})$")


def _cpp_code(text: str) -> str:
    """``text`` with its comments, preprocessor lines and string and character literals
    blanked (newlines kept, so that offsets keep their line)."""
    token = re.compile(r'//[^\n]*|/\*.*?\*/|"(?:\\.|[^"\\\n])*"|\'(?:\\.|[^\'\\\n])*\'|^[ \t]*#(?:\\\n|[^\n])*',
                       re.S | re.M)
    return token.sub(lambda m: re.sub(r"[^\n]", " ", m.group(0)), text)


def _cpp_functions(text: str):
    """(name, first line, last line) of every function body in a C++ source: a brace
    outside any function whose declaration ends in ``)`` (or in const, noexcept,
    override, final, or a constructor's member initializers) opens one; namespaces,
    classes, structs, enums and brace initializers are walked into or over."""
    code = _cpp_code(text)
    stack, header, header_at, out = [], "", 0, []
    for i, ch in enumerate(code):
        in_function = "function" in stack
        if ch == "{":
            if in_function or (stack and stack[-1] == "other"):
                stack.append("block" if in_function else "other")
                continue
            head = header.strip()
            before = head.rstrip()
            initializers = re.search(r"\)\s*(?:const\s*)?(?:noexcept\s*)?:(?!:)", head)
            if re.match(r"(namespace\b|extern\s*$)", head):
                stack.append("namespace")
            elif re.match(r"(template\s*<.*>\s*)?(class|struct|union|enum)\b", head, re.S) and "(" not in head:
                stack.append("class")
            elif (before.endswith(")") or re.search(r"\b(const|noexcept|override|final)$", before)
                  or (initializers and before.endswith("}"))):
                name = re.search(r"(operator\s*\S+?|[~\w:]+)\s*\(", head)
                start = code.count("\n", 0, header_at + len(header) - len(header.lstrip())) + 1
                stack.append("function")
                out.append([name.group(1) if name else head[:40], start, None])
            else:
                stack.append("other")
                header += ch
                continue
            header, header_at = "", i + 1
        elif ch == "}":
            kind = stack.pop() if stack else "namespace"
            if kind == "function" and "function" not in stack:
                out[-1][2] = code.count("\n", 0, i) + 1
            if kind in ("function", "namespace", "class"):
                header, header_at = "", i + 1
            elif kind == "other" and not in_function:
                header += ch
        elif not in_function:
            if ch == ";" and not (stack and stack[-1] == "other"):
                header, header_at = "", i + 1
            elif not (stack and stack[-1] == "other"):
                header += ch
    return [tuple(f) for f in out]


def _cpp_says_why(lines: list[str], first: int) -> bool:
    """Whether the comment block directly above line ``first`` (1-based) holds an
    ``evohum-size`` reason."""
    k = first - 2
    while k >= 0 and lines[k].lstrip().startswith("//"):
        if CPP_WHY_LONG.match(lines[k]):
            return True
        k -= 1
    return False


CPP_SOURCES = sorted(p.name for p in CPP.iterdir() if p.suffix in (".cpp", ".hpp", ".h", ".cc"))


@pytest.mark.parametrize("source", CPP_SOURCES)
def test_cpp_sources_and_functions_are_short_or_say_why(source):
    text = (CPP / source).read_text(encoding="utf-8")
    lines = text.splitlines()
    if len(lines) > MAX_CPP_FILE_LINES:
        head = next(i for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("//"))
        assert any(CPP_WHY_LONG.match(line) for line in lines[:head]), (
            f"cpp/{source}: {len(lines)} lines and no '// evohum-size: <reason>' at its head")
    long = [f"{name} (line {first}): {last - first + 1} lines" for name, first, last in _cpp_functions(text)
            if last - first + 1 > MAX_CPP_FUNCTION_LINES and not _cpp_says_why(lines, first)]
    assert long == [], f"cpp/{source}: functions over {MAX_CPP_FUNCTION_LINES} lines with no '// evohum-size: <reason>' above"


def test_the_cpp_function_finder_finds_the_functions_of_a_source():
    text = """#include "foo.hpp"
namespace evohum {
namespace {
struct Key { int a{0}; };
const int kTable[] = {1, 2};
}  // namespace
Foo::Foo(int a, int b) : a_(a), b_{b} {
  if (a) { b_ = 1; }
}
int Foo::get() const {
  auto f = [](int x) { return x; };  // a { in a comment
  return f(a_);
}
extern "C" {
void c_entry() { }
}
}  // namespace evohum
"""
    assert _cpp_functions(text) == [("Foo::Foo", 7, 9), ("Foo::get", 10, 13), ("c_entry", 15, 15)]


#: A run directory's files whose format evohum.rundir owns (names, reading, checks, writing).
RUN_FILES = ("config.json", "best.json", "history.csv")
#: Modules that may spell one of :data:`RUN_FILES` out as a path, each with its reason.
RUN_FILE_SPELLERS = {
    "evohum.rundir": "the module that owns the format",
}


def _code_strings(tree: ast.AST):
    """(text, line) of every string constant that is not a docstring (f-string parts too)."""
    docstrings = {id(node.body[0].value) for node in ast.walk(tree)
                  if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
                  and node.body and isinstance(node.body[0], ast.Expr)
                  and isinstance(node.body[0].value, ast.Constant) and isinstance(node.body[0].value.value, str)}
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
            yield node.value, node.lineno


def test_only_the_run_directory_module_names_its_files():
    """A path to config.json, best.json or history.csv (``out / "best.json"``, a glob
    ``"runs/*/*/best.json"``) is spelt only in evohum.rundir: every other module takes
    the name (``BEST``, ``RunDir(out).best``) and the reader (``read_best``, ...) from it,
    so the format has one owner. A message or help text that mentions a file is prose,
    not a path, and is not counted."""
    spelt = []
    for module, path in MODULES.items():
        if module in RUN_FILE_SPELLERS:
            continue
        for text, line in _code_strings(ast.parse(path.read_text())):
            for name in RUN_FILES:
                if text == name or text.endswith("/" + name):
                    spelt.append(f"{module}, line {line}: {text!r}")
    assert spelt == [], "take the name and the reader from evohum.rundir:\n" + "\n".join(spelt)

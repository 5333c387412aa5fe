"""The study spec: a TOML or JSON grid of tasks, algorithms, seeds and variants, checked
key by key."""


import copy
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

from evohum.fileio import read_table_file
from evohum.options import suggest
from evohum.run.options import sections
from evohum.search.registry import PAIR_NAME, PAPER_PAIR, algorithm_choices, algorithm_names
from evohum.tasks import get_task

STUDY_FORMAT = "evohum-study-1"
SPEC_KEYS = ("name", "description", "tasks", "algorithms", "seeds", "population", "generations", "base", "variants")
SECTIONS = sections()
VARIANT_KEYS = (*SECTIONS, "tasks")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
#: The most seeds a study may list: far more than any study runs, and a typo such as
#: "0-99999999" is refused at once instead of filling the memory.
MAX_SEEDS = 10_000

# ---------------------------------------------------------------------------------------
# The spec


def parse_seeds(value: Any) -> tuple[int, ...]:
    """Seeds from a list of ints or a text such as ``"0-9"`` or ``"0,3,5-7"``.

    >>> parse_seeds("0-3,7")
    (0, 1, 2, 3, 7)
    >>> parse_seeds([4, 2])
    (4, 2)
    """
    if isinstance(value, str):
        seeds: list[int] = []
        for part in value.replace(" ", "").split(","):
            m = re.fullmatch(r"(\d+)(?:-(\d+))?", part)
            if not m:
                raise ValueError(f"seeds {value!r}: expected numbers and ranges like '0-9' or '0,3,5-7'")
            lo, hi = int(m.group(1)), int(m.group(2) or m.group(1))
            if hi < lo:
                raise ValueError(f"seeds {value!r}: the range {part!r} is empty")
            if len(seeds) + hi - lo + 1 > MAX_SEEDS:
                raise ValueError(f"seeds {value!r}: more than {MAX_SEEDS} seeds")
            seeds.extend(range(lo, hi + 1))
    elif isinstance(value, (list, tuple)):
        for s in value:
            if isinstance(s, bool) or not isinstance(s, int) or s < 0:
                raise ValueError(f"seeds should be non-negative whole numbers, got {s!r}")
        seeds = list(value)
        if len(seeds) > MAX_SEEDS:
            raise ValueError(f"seeds lists {len(seeds)} seeds, more than {MAX_SEEDS}")
    else:
        raise TypeError(f"seeds should be a list of numbers or a text like '0-9', got {type(value).__name__} {value!r}")
    if not seeds:
        raise ValueError("seeds is empty: a study needs at least one seed")
    dupes = sorted({s for s in seeds if seeds.count(s) > 1})
    if dupes:
        raise ValueError(f"seeds lists {dupes[0]} more than once")
    return tuple(seeds)


def _algorithms(value: Any) -> tuple[str, ...]:
    """A study's algorithms: one registered algorithm, or the paper's pair (by its name,
    or listed), in registration order; a run holds one of them or the pair."""
    names = algorithm_names()
    if isinstance(value, str):
        if value == PAIR_NAME:
            return PAPER_PAIR
        value = [value]
    if not isinstance(value, (list, tuple)) or not value:
        raise ValueError(f"algorithms should be one of {', '.join(map(repr, algorithm_choices()))} or a list of "
                         f"them, got {value!r}")
    for a in value:
        if a not in names:
            raise ValueError(f"unknown algorithm {a!r} in the study spec{suggest(a, algorithm_choices(), valid='listed')}")
    chosen = tuple(a for a in names if a in value)
    if len(chosen) > 1 and chosen != PAPER_PAIR:
        raise ValueError(f"a study runs one algorithm or the paper's pair ({PAIR_NAME!r}: {', '.join(PAPER_PAIR)}), "
                         f"got {', '.join(chosen)}; make one study per algorithm")
    return chosen


def _sections(table: Any, where: str, allowed: tuple[str, ...]) -> dict:
    if not isinstance(table, dict):
        raise TypeError(f"{where} should be a table of config sections ({', '.join(SECTIONS)}), got {type(table).__name__}")
    for key, value in table.items():
        if key not in allowed:
            raise ValueError(f"unknown section {key!r} in {where}{suggest(key, allowed, valid='listed')}")
        if key == "tasks":
            continue
        if not isinstance(value, dict):
            raise TypeError(f"{where}.{key} should be a table of options, got {type(value).__name__}")
        if key == "run":
            for bad in ("seed", "algorithm"):
                if bad in value:
                    plural = "seeds" if bad == "seed" else "algorithms"
                    raise ValueError(f"{where}.run.{bad}: a study sets {plural!r} at the top of the spec, not per config")
        if key in algorithm_names():
            for bad in ("population", "generations"):
                if bad in value:
                    raise ValueError(f"{where}.{key}.{bad}: set the budget with 'population' and 'generations' at the "
                                     f"top of the spec, so that both algorithms get the same one")
    return copy.deepcopy(table)


def _merge(base: dict, over: dict) -> dict:
    """``over`` merged into a copy of ``base``, tables recursively."""
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


@dataclass(frozen=True)
class StudySpec:
    """A study's grid. ``tasks``: registered names or absolute paths of .py task files;
    ``variants``: name -> config sections (plus an optional ``tasks`` list restricting the
    variant), merged over ``base``; ``population``/``generations``: the budget of both
    algorithms (None: the configuration's, the paper's 100 x 50 by default)."""

    name: str
    tasks: tuple[str, ...]
    algorithms: tuple[str, ...]
    seeds: tuple[int, ...]
    population: int | None = None
    generations: int | None = None
    base: dict = field(default_factory=dict)
    variants: dict = field(default_factory=lambda: {"default": {}})
    description: str = ""

    @classmethod
    def from_dict(cls, data: Any, *, base_dir: str | Path | None = None, default_name: str = "study") -> "StudySpec":
        """Check a spec table strictly: unknown keys raise ValueError with the close match."""
        if not isinstance(data, dict):
            raise TypeError(f"a study spec should be a table, got {type(data).__name__}")
        for key in data:
            if key not in SPEC_KEYS:
                raise ValueError(f"unknown key {key!r} in the study spec{suggest(key, SPEC_KEYS, valid='listed')}")
        for key in ("tasks", "seeds"):
            if key not in data:
                raise ValueError(f"the study spec needs {key!r}")
        tasks = data["tasks"]
        if isinstance(tasks, str):
            tasks = [tasks]
        if not isinstance(tasks, list) or not tasks or not all(isinstance(t, str) for t in tasks):
            raise ValueError(f"tasks should be a non-empty list of task names or .py files, got {data['tasks']!r}")
        tasks = tuple(_task_ref(t, base_dir) for t in tasks)
        budget = {}
        for key in ("population", "generations"):
            v = data.get(key)
            if v is not None and (isinstance(v, bool) or not isinstance(v, int)):
                raise TypeError(f"{key} should be a whole number, got {type(v).__name__} {v!r}")
            budget[key] = v
        name = data.get("name", default_name)
        description = data.get("description", "")
        if not isinstance(name, str) or not isinstance(description, str):
            raise TypeError("name and description should be text")
        base = _sections(data.get("base", {}), "base", SECTIONS)
        raw_variants = data.get("variants", {"default": {}})
        if not isinstance(raw_variants, dict) or not raw_variants:
            raise ValueError("variants should be a non-empty table of named config variants, e.g. [variants.default]")
        variants = {}
        for vname, table in raw_variants.items():
            if not _NAME.match(vname):
                raise ValueError(f"variant name {vname!r} should be letters, digits, '_', '-' or '.' (it names a directory)")
            variants[vname] = _sections(table, f"variant {vname!r}", VARIANT_KEYS)
            if "tasks" in table:
                only = table["tasks"]
                if isinstance(only, str):
                    only = [only]
                refs = tuple(_task_ref(t, base_dir) for t in only) if isinstance(only, list) else ()
                if not refs or any(r not in tasks for r in refs):
                    raise ValueError(f"variant {vname!r}: tasks should list some of the study's tasks {list(tasks)}, got {table['tasks']!r}")
                variants[vname]["tasks"] = list(refs)
        return cls(name=name, tasks=tasks, algorithms=_algorithms(data.get("algorithms", PAIR_NAME)),
                   seeds=parse_seeds(data["seeds"]), population=budget["population"],
                   generations=budget["generations"], base=base, variants=variants, description=description)

    def to_dict(self) -> dict:
        out = {"name": self.name, "description": self.description, "tasks": list(self.tasks),
               "algorithms": list(self.algorithms), "seeds": list(self.seeds)}
        for key in ("population", "generations"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        out["base"] = copy.deepcopy(self.base)
        out["variants"] = copy.deepcopy(self.variants)
        return out

    def with_seeds(self, seeds: Iterable[int] | str) -> "StudySpec":
        d = self.to_dict()
        d["seeds"] = list(parse_seeds(seeds if isinstance(seeds, str) else list(seeds)))
        return StudySpec.from_dict(d)

    @property
    def algorithm(self) -> str:
        """The experiment's ``run.algorithm``: the one algorithm, or the pair's name."""
        return PAIR_NAME if self.algorithms == PAPER_PAIR else self.algorithms[0]

    def pinned(self) -> "StudySpec":
        """The same spec with each registered task name made an explicit ``name-vN``
        (the version this evohum runs), so that a resumed study keeps its task versions."""
        def pin(ref: str) -> str:
            if ref.endswith(".py"):
                return ref
            cls = get_task(ref)
            return f"{cls.name}-v{cls.version}"

        d = self.to_dict()
        d["tasks"] = [pin(t) for t in self.tasks]
        for table in d["variants"].values():
            if "tasks" in table:
                table["tasks"] = [pin(t) for t in table["tasks"]]
        return StudySpec.from_dict(d)

    def variant_config(self, variant: str) -> dict:
        """The config sections of ``variant``: its tables merged over the base."""
        v = {k: t for k, t in self.variants[variant].items() if k != "tasks"}
        return _merge(self.base, v)

    def variant_tasks(self, variant: str) -> tuple[str, ...]:
        only = self.variants[variant].get("tasks")
        return tuple(t for t in self.tasks if only is None or t in only)


def _task_ref(text: str, base_dir: str | Path | None) -> str:
    """A registered task name as given, or a .py task file as an absolute path (tried
    relative to the working directory, then to the spec's directory)."""
    if not text.endswith(".py"):
        return text
    path = Path(text)
    if not path.is_absolute() and not path.exists() and base_dir is not None and (Path(base_dir) / path).exists():
        path = Path(base_dir) / path
    if not path.exists():
        raise FileNotFoundError(f"task file not found: {text}")
    return str(path.resolve())


def load_spec(path: str | Path) -> StudySpec:
    """Read and check a spec file: TOML (``.toml``) or JSON (anything else)."""
    path = Path(path)
    data = read_table_file(path, "study spec")
    try:
        return StudySpec.from_dict(data, base_dir=path.parent, default_name=path.stem)
    except (ValueError, TypeError) as e:
        raise type(e)(f"{path}: {e}") from None

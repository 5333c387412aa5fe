"""Coverage-guided campaigns with atheris (``pip install 'evohum[fuzz]'``), and the
replay of saved inputs that the default test run makes without it."""

from __future__ import annotations

import gc
import shutil
import sys
import types
from pathlib import Path

from evohum.fuzz.targets import REPO, TARGETS, run_one, seed_inputs

__all__ = ["corpus_dir", "crash_dir", "saved_inputs", "prepare_workdir", "campaign", "replay_inputs"]


def corpus_dir(target: str) -> Path:
    """The saved corpus of ``target`` in the checkout (replayed by the tests)."""
    return REPO / "tests" / "fuzz" / "corpus" / target


def crash_dir(target: str) -> Path:
    """The inputs that once crashed ``target`` (fixed; replayed by the tests)."""
    return REPO / "tests" / "fuzz" / "crashes" / target


def saved_inputs(target: str) -> list[Path]:
    """Every input the tests replay for ``target``: its seeds, its saved corpus and its
    crash inputs, in a stable order."""
    files = list(seed_inputs(target))
    for folder in (corpus_dir(target), crash_dir(target)):
        if folder.is_dir():
            files += sorted(p for p in folder.iterdir() if p.is_file() and not p.name.startswith("."))
    return files


def replay_inputs(target: str, files: list[Path] | None = None) -> int:
    """Run ``target``'s harness on each saved input (a finding raises, naming the file).
    Returns how many were run."""
    files = saved_inputs(target) if files is None else files
    for path in files:
        try:
            run_one(target, path.read_bytes())
        except BaseException as e:
            raise AssertionError(f"fuzz target {target}: input {path} fails: {type(e).__name__}: {e}") from e
    return len(files)


def prepare_workdir(target: str, work: Path) -> Path:
    """A working corpus for a campaign: ``work/corpus`` filled with the saved inputs
    (libFuzzer adds the new ones there, outside the checkout)."""
    corpus = work / "corpus"
    corpus.mkdir(parents=True, exist_ok=True)
    (work / "crashes").mkdir(exist_ok=True)
    for i, path in enumerate(saved_inputs(target)):
        dest = corpus / f"saved-{i:04d}-{path.name}"
        if not dest.exists():
            shutil.copyfile(path, dest)
    return corpus


def _instrument(atheris) -> int:
    """Coverage instrumentation of evohum's own Python functions (atheris's
    ``instrument_all`` takes minutes on everything numpy and matplotlib load, and
    coverage of them does not guide the fuzzer to evohum's checks). Returns how many."""
    package = str(Path(__file__).resolve().parents[1])
    funcs = [f for f in gc.get_objects() if isinstance(f, types.FunctionType)
             and f.__code__.co_filename.startswith(package)]
    for f in funcs:
        atheris.instrument_func(f)
    print(f"INFO: instrumented {len(funcs)} evohum functions", file=sys.stderr)
    return len(funcs)


def campaign(target: str, runs: int, work: Path, *, timeout: int = 5, max_len: int = 65536,
             extra: list[str] | None = None) -> None:
    """A libFuzzer campaign of ``runs`` executions of ``target`` under atheris, its new
    inputs in ``work/corpus`` and any crash input in ``work/crashes``. libFuzzer ends
    the process when it is done (its last line: ``Done N runs in S second(s)``)."""
    try:
        import atheris
    except ImportError:
        raise ImportError("fuzzing needs atheris: pip install 'evohum[fuzz]'") from None
    if target not in TARGETS:
        raise ValueError(f"unknown fuzz target {target!r}; targets: {', '.join(TARGETS)}")
    corpus = prepare_workdir(target, work)
    one_input = TARGETS[target].one_input
    _instrument(atheris)
    argv = [sys.argv[0], str(corpus), f"-runs={runs}", f"-timeout={timeout}", f"-max_len={max_len}",
            f"-artifact_prefix={work / 'crashes'}/", "-rss_limit_mb=4096", "-print_final_stats=1", *(extra or [])]
    atheris.Setup(argv, one_input)
    atheris.Fuzz()

"""The ``evohum`` command: subcommands that forward to each tool's main(argv), and one
version, written in python/evohum/__init__.py and read by the package metadata."""

import importlib
import importlib.metadata
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import evohum
from evohum.cli import COMMANDS, main


def test_the_version_is_written_once_and_the_metadata_reads_it():
    assert importlib.metadata.version("evohum") == evohum.__version__


def test_the_help_lists_every_subcommand(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for name in ("run", "replay", "robustness", "study", "bench", "accuracy"):
        assert f"  {name} " in out
    assert main([]) == 2
    assert main(["--version"]) == 0 and capsys.readouterr().out.strip() == f"evohum {evohum.__version__}"


def test_an_unknown_subcommand_suggests_the_close_one(capsys):
    assert main(["replya"]) == 2
    assert "did you mean 'replay'?" in capsys.readouterr().err


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_each_subcommand_forwards_the_rest_of_the_line_to_its_main(name, monkeypatch):
    module = importlib.import_module(COMMANDS[name][0])
    seen = []
    monkeypatch.setattr(module, "main", lambda argv: seen.append(argv) or 7)
    assert main([name, "--flag", "value"]) == 7
    assert seen == [["--flag", "value"]]


def test_the_installed_command_and_python_m_evohum_run_a_subcommand():
    script = shutil.which("evohum", path=str(Path(sys.executable).parent))
    assert script, "the evohum console script is not installed (pip install -e .)"
    for cmd in ([script, "replay", "--help"], [sys.executable, "-m", "evohum", "replay", "--help"]):
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr
        assert "--allow-mismatch" in proc.stdout


def test_the_python_m_forms_the_usage_names_exist_and_the_others_do_not():
    """``evohum --help`` says which subcommands are also ``python -m evohum.NAME``: each of
    those is a module that runs the subcommand's ``main``, and no other subcommand is."""
    import importlib
    import importlib.util

    from evohum.cli import COMMANDS, PYTHON_M

    def runnable(module: str) -> bool:  # what python -m accepts: a module, or a package with __main__
        spec = importlib.util.find_spec(module)
        if spec is None or spec.submodule_search_locations is None:
            return spec is not None
        return importlib.util.find_spec(f"{module}.__main__") is not None

    for name in COMMANDS:
        module = f"evohum.{name.replace('-', '_')}"
        assert runnable(module) == (name in PYTHON_M), name
        spec = importlib.util.find_spec(module)
        if name in PYTHON_M and spec.submodule_search_locations is None:  # a module file: it runs the subcommand's main
            assert importlib.import_module(module).main is importlib.import_module(COMMANDS[name][0]).main, name

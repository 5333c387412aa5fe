"""The ``evohum`` command: the command-line tools under one name.

    evohum run handstand --seed 3          python -m evohum.experiment handstand --seed 3
    evohum run handstand --executor ray --ray-address auto     (on a Ray cluster: docs/ray.md)
    evohum replay examples/limbo.json      python -m evohum.replay examples/limbo.json
    evohum robustness examples/limbo.json  python -m evohum.robustness examples/limbo.json
    evohum study studies/grid.toml         python -m evohum.study studies/grid.toml
    evohum bench                           python -m evohum.bench
    evohum accuracy                        python -m evohum.accuracy
    evohum claims runs/study               python -m evohum.claims runs/study

Each subcommand hands the rest of the command line to that module's ``main(argv)``,
so its options, help and exit status are the module's; the ``python -m`` forms keep
working.
"""

from __future__ import annotations

import difflib
import importlib
import sys

__all__ = ["COMMANDS", "main"]

#: subcommand -> (module whose ``main(argv)`` it runs, one line of help).
COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("evohum.experiment", "evolve a behaviour with the GA and/or hill climbing (a run directory)"),
    "replay": ("evohum.replay", "re-simulate a best.json or an examples/ genome: viewer, video, trajectory"),
    "robustness": ("evohum.robustness", "replay a best.json's genomes in perturbed worlds and the other engine"),
    "study": ("evohum.study", "a grid of tasks, seeds and variants on all cores or a Ray cluster, with statistics"),
    "bench": ("evohum.bench", "simulation speed, and MuJoCo on the same model"),
    "accuracy": ("evohum.accuracy", "how dt and the other physics settings change results"),
    "claims": ("evohum.claims", "the paper's claims C1-C6 tested on a study, with intervals"),
}


def usage() -> str:
    from . import __version__

    width = max(map(len, COMMANDS))
    lines = [f"usage: evohum COMMAND [ARGS...]   (evohum {__version__})", "",
             "Evolutionary behaviour acquisition for a simulated HOAP-1 humanoid.", "", "commands:"]
    lines += [f"  {name:<{width}}  {text}" for name, (_, text) in COMMANDS.items()]
    lines += ["", "evohum COMMAND --help shows a command's options; "
                  "evohum run is also python -m evohum.experiment, the others python -m evohum.COMMAND."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv:
        print(usage(), file=sys.stderr)
        return 2
    if argv[0] in ("-h", "--help", "help"):
        print(usage())
        return 0
    if argv[0] == "--version":
        from . import __version__

        print(f"evohum {__version__}")
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        close = difflib.get_close_matches(name, list(COMMANDS), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else f"; commands: {', '.join(COMMANDS)}"
        print(f"evohum: unknown command {name!r}{hint}", file=sys.stderr)
        return 2
    module = importlib.import_module(COMMANDS[name][0])
    return int(module.main(rest) or 0)


if __name__ == "__main__":
    raise SystemExit(main())

"""The ``evohum`` command: the command-line tools under one name.

    evohum run handstand --seed 3          python -m evohum.experiment handstand --seed 3
    evohum run handstand --executor ray --ray-address auto     (on a Ray cluster: docs/guide/ray.md)
    evohum replay examples/limbo.json      python -m evohum.replay examples/limbo.json
    evohum robustness examples/limbo.json  python -m evohum.robustness examples/limbo.json
    evohum study studies/servo.toml        python -m evohum.study studies/servo.toml
    evohum bench                           python -m evohum.bench
    evohum accuracy                        python -m evohum.accuracy
    evohum claims runs/study               python -m evohum.claims runs/study
    evohum select STUDY... --validation-seed 2 --test-seed 3
    evohum torques examples/handstand-v2-sendable.json
    evohum export RUN/best.json examples/NAME.json --algorithm ga --how ... --command ... --budget ...
    evohum publish runs/confirm-handstand-v2
    evohum effort-scales runs/confirm-handstand-v3 runs/v3-effort-handstand-x1.5 --out docs/studies/v3-effort
    evohum fuzz urdf --runs 100000          python -m evohum.fuzz urdf --runs 100000
    evohum robot-ready runs/handstand-robot-seed*   (robot-ready runs over seeds)
    evohum compare docs/studies/confirm-handstand-v3 runs/s1-cmaes-handstand --task handstand-v3

Each subcommand hands the rest of the command line to its module's ``main(argv)``
(``evohum.cli.<subcommand>``),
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
    "run": ("evohum.cli.run", "evolve a behaviour with the GA and/or hill climbing (a run directory)"),
    "replay": ("evohum.cli.replay", "re-simulate a best.json or an examples/ genome: viewer, video, trajectory"),
    "robustness": ("evohum.cli.robustness", "replay a best.json's genomes in perturbed worlds and the other engine"),
    "study": ("evohum.cli.study", "a grid of tasks, seeds and variants on all cores or a Ray cluster, with statistics"),
    "bench": ("evohum.cli.bench", "simulation speed, and MuJoCo on the same model"),
    "accuracy": ("evohum.cli.accuracy", "how dt and the other physics settings change results"),
    "claims": ("evohum.cli.claims", "the paper's claims C1-C6 tested on a study, with intervals"),
    "select": ("evohum.cli.select", "one candidate per seed from several studies, chosen on validation worlds"),
    "torques": ("evohum.cli.torques", "replay a behaviour with its motors capped at the joints' torque limits, and PD"),
    "export": ("evohum.cli.export", "ship a run's best as a replay-checked examples/ file with its provenance"),
    "publish": ("evohum.cli.publish", "a finished study's summaries into docs/ and its median seed's best into examples/"),
    "servo-accuracy": ("evohum.cli.servo_accuracy", "the v3 servos against their exact solution (BENCHMARKS.md)"),
    "limbo-bests": ("evohum.cli.limbo", "the limbo bests of several studies side by side: posture, bow or fell"),
    "effort-scales": ("evohum.cli.effort", "a behaviour's success against the motors' effort scale, over studies"),
    "fuzz": ("evohum.cli.fuzz", "fuzz one of the file readers with atheris, or replay the saved corpus"),
    "robot-ready": ("evohum.cli.robot", "finished robot-ready runs side by side: sendable counts over seeds"),
    "compare": ("evohum.cli.compare", "algorithms of several studies side by side on one task, paired on seeds"),
}


#: the subcommands that also run as ``python -m evohum.<name>`` (a module of that name).
PYTHON_M = ("replay", "robustness", "study", "bench", "accuracy", "claims", "fuzz")


def usage() -> str:
    from evohum._version import __version__

    width = max(map(len, COMMANDS))
    lines = [f"usage: evohum COMMAND [ARGS...]   (evohum {__version__})", "",
             "Evolutionary behaviour acquisition for a simulated HOAP-1 humanoid.", "", "commands:"]
    lines += [f"  {name:<{width}}  {text}" for name, (_, text) in COMMANDS.items()]
    lines += ["", "evohum COMMAND --help shows a command's options. evohum run is also python -m evohum.experiment;",
              f"{', '.join(PYTHON_M)} are also python -m evohum.COMMAND."]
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
        from evohum._version import __version__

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

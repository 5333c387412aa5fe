"""A whole study: plan, run and summarise (the library behind ``evohum study``)."""


import concurrent.futures as cf
import json
import os
from pathlib import Path

from evohum._version import __version__
from evohum.analysis.study.execute import execute
from evohum.analysis.study.plan import PlannedRun, plan_study
from evohum.analysis.study.report import collect, load_result, study_csv, write_outputs
from evohum.analysis.study.spec import STUDY_FORMAT, StudySpec
from evohum.fileio import atomic_write_json, atomic_write_text, directory_holder, directory_lock

# ---------------------------------------------------------------------------------------
# The study


def _study_json(spec: StudySpec) -> dict:
    return {"format": STUDY_FORMAT, "evohum": __version__, "spec": spec.to_dict()}


def load_study(out: str | Path) -> StudySpec:
    """The spec a study directory was started with."""
    path = Path(out) / "study.json"
    if not path.exists():
        raise FileNotFoundError(f"{out}: no study.json, so no study to resume")
    data = json.loads(path.read_text())
    if data.get("format") != STUDY_FORMAT:
        raise ValueError(f"{path}: study format {data.get('format')!r}, this evohum reads {STUDY_FORMAT}")
    return StudySpec.from_dict(data["spec"])


def run_study(spec: StudySpec, out: str | Path, *, resume: bool = False, jobs: int | None = None,
              progress: bool = True, executor: cf.Executor | str | None = None,
              ray_address: str | None = None) -> dict:
    """Run (or continue) a study and write its outputs. Returns {"planned", "finished",
    "ran", "failures", "files"}; raises :class:`~evohum.analysis.study.execute.Interrupted` at Ctrl-C (finished runs are kept).
    ``executor`` and ``ray_address`` as for :func:`execute`."""
    out = Path(out)
    spec = spec.pinned()
    jobs = jobs or os.cpu_count() or 1
    if jobs < 1:
        raise ValueError(f"jobs should be >= 1, got {jobs}")
    if not resume and (out / "study.json").exists():
        raise FileExistsError(f"{out} already holds a study; continue it with --resume {out} or choose another --out")
    plan_study(spec, out)  # a spec error is raised before anything is made in out
    with directory_lock(out, "study"):  # one process runs a study at a time
        return _run_locked(spec, out, jobs, progress, executor, ray_address)


def _run_locked(spec: StudySpec, out: Path, jobs: int, progress: bool, executor, ray_address) -> dict:
    planned = plan_study(spec, out)
    atomic_write_json(out / "study.json", _study_json(spec))
    todo = [r for r in planned if r.status != "finished"]

    def partial(run: PlannedRun) -> None:  # study.csv grows while the study runs
        atomic_write_text(out / "study.csv", study_csv(collect(planned), planned))

    failures = execute(planned, jobs=jobs, progress=progress, executor=executor, on_finished=partial,
                       ray_address=ray_address)
    files = write_outputs(out, spec, planned, failures)
    finished = sum(1 for r in planned if load_result(r) is not None)
    return {"planned": len(planned), "finished": finished, "ran": len(todo), "failures": failures, "files": files}


def _describe_variant(spec: StudySpec, name: str) -> str:
    flat = []

    def walk(prefix: str, table: dict) -> None:
        for k, v in table.items():
            if isinstance(v, dict):
                walk(f"{prefix}{k}.", v)
            else:
                flat.append(f"{prefix}{k} = {json.dumps(v)}")

    walk("", {k: v for k, v in spec.variants[name].items() if k != "tasks"})
    text = ", ".join(flat) or "(the base configuration)"
    if "tasks" in spec.variants[name]:
        text += f"; only for {', '.join(Path(t).stem for t in spec.variants[name]['tasks'])}"
    return text


def _progress_text(run: PlannedRun) -> str:
    """"ga 5100/5100 best 176.17 (limbo_posture), hillclimb 1610/5100 best 164.03"."""
    parts = []
    for name, p in run.progress.items():
        pop, gens = run.budgets.get(name, (0, 0))
        text = f"{name} {p['evaluations']}/{pop * (gens + 1)}"
        if p["best"] is not None:
            text += f" best {p['best']:.2f}"
            if p["verdict"] and run.verdicts:
                text += f" ({run.verdicts[0]})"
        parts.append(text)
    return ", ".join(parts)


def print_plan(spec: StudySpec, planned: list[PlannedRun], out: Path) -> None:
    n_tasks = len(spec.tasks)
    print(f"study {spec.name!r} in {out}: {len(spec.variants)} variant(s), {n_tasks} task(s), {len(spec.seeds)} seed(s):"
          f" {len(planned)} runs; algorithms {', '.join(spec.algorithms)}")
    if spec.base:
        print("base config: " + json.dumps(spec.base))
    print("variants (merged over the base config):")
    for name in spec.variants:
        print(f"  {name}: {_describe_variant(spec, name)}")
    width = max(len(r.variant) for r in planned)
    print(f"\n  {'variant':<{width}}  {'task':<14} {'seed':>5}  {'status':<11} {'episodes':>8}  {'run directory':<24}"
          f"  progress (evaluations done, best so far)")
    for r in planned:  # a run another process is writing shows as running (its checkpoint says how far)
        status = "running" if r.status != "finished" and directory_holder(out / r.rel_dir) else r.status
        print(f"  {r.variant:<{width}}  {r.task_id:<14} {r.seed:>5}  {status:<11} {r.episodes:>8}  {r.rel_dir:<24}"
              f"  {_progress_text(r)}")
    todo = [r for r in planned if r.status != "finished"]
    episodes = sum(r.remaining_episodes for r in todo)
    seconds = sum(r.remaining_episodes * r.episode_seconds for r in todo)
    print(f"\n{len(todo)} run(s) to do ({len(planned) - len(todo)} finished): {episodes} episodes, at most "
          f"{seconds / 3600:.1f} simulated hours (an episode ends early at a fall)")
    holder = directory_holder(out)
    if holder:
        print(f"the study is running now ({holder}): another --resume is refused until it ends")

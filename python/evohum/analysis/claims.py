"""The paper's claims C1-C6 tested on a study: ``python -m evohum.claims STUDY_DIR``.

Reads a finished (or partly finished) study of ``python -m evohum.study`` and writes
``claims.md`` and ``claims.json`` beside its summary: for each variant and task the
evidence for each claim of the paper (sections 4-5, Fig. 3-5), over the seeds, with
intervals. The claims that compare the algorithms (C3-C5, K2) need both to have run; a
study of the GA alone (study V3-E's effort scales) reports C1 or C2 (or K1), with C1's
and C6's courses.

- C1 (handstand): the GA evolves a handstand: its success rate (Wilson interval); and
  the course the paper describes, "the knees bend while the legs rise and then
  stretch": in each GA handstand (re-simulated), whether the knees flex beyond their
  standby angle while the ankles rise, and end straighter than that largest bend
  (:data:`KNEE_MARGIN_DEG`). (Its arms "open wide, then close" is not checked: the v2
  joint set evolves shoulder pitch, not shoulder roll.)
- C2 (limbo): the GA reaches a limbo posture (leaning back, under the bar, held).
- C3 (handstand): hill climbing improves only up to about generation 3 and ends in a
  stable but premature posture: its success rate against the GA's (paired over seeds:
  the difference of the rates, the sign test), the generation of its last improvement
  (median over seeds), and whether its best is stable.
- C4 (limbo): hill climbing leads until about generation 20, then the GA leads by about
  5 cm: paired GA - hill climbing best-so-far differences at generation 20 and at the
  end, with bootstrap intervals and Wilcoxon tests.
- C5: hill climbing has the lower fall rates: the paired difference of mean fall rates.
- C6 (limbo): the robot first bends forward, then leans back: in the GA's best of each
  seed, the trunk's most forward pitch before its final lean back (re-simulated).

And on a kick-v1 study the claims of evohum's study K (docs/research/reproduction.md),
the paper's generality claim put to a third behaviour:

- K1 (kick): the GA evolves a kick (the ``kick`` verdict): its success rate (Wilson
  interval) and the ball's forward distance over the seeds (median, bootstrap interval).
- K2: GA against hill climbing: the paired difference of the success rates (sign test)
  and of the distances (Wilcoxon).

A verdict is "reproduced", "not reproduced" or "reversed" only where the numbers say so
at the 95 % level; otherwise "inconclusive" with the numbers.

With ``--exact`` (v3 physics), each best is also replayed in the exact capped solution
(:func:`evohum.run.replay.exact_scores`: no welds within effort) and C1, C2 or K1 is
counted there too, with the seeds whose verdict or fall differs: study V3's verdicts
are stated on that count where the two differ (docs/research/reproduction.md).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from evohum.analysis.stats import bootstrap_ci, paired_comparison, success_rate
from evohum.rundir import BEST
from evohum.search.registry import GA, HC
from evohum.tasks import parse_task_id

__all__ = ["BEHAVIOUR_VERDICTS", "held", "exact_replay", "analyse", "markdown", "knee_course", "direction_verdict", "paired", "last_improvement", "KNEE_MARGIN_DEG"]


#: The behaviour verdict a claim counts, by task name (a best that fell never counts).
BEHAVIOUR_VERDICTS = {"handstand": "handstand", "limbo": "limbo_posture", "kick": "kick"}


def _runs(study: Path):
    from evohum.analysis.study import collect, load_study, plan_study

    spec = load_study(study)
    planned = plan_study(spec, study)
    return spec, collect(planned)


def last_improvement(best_so_far: np.ndarray) -> int:
    """The last generation whose best-so-far rose (0 if it never did)."""
    rises = np.flatnonzero(np.diff(best_so_far) > 1e-12)
    return int(rises[-1] + 1) if len(rises) else 0


def paired(a, b, *, successes: bool = False) -> dict:
    """Paired GA - hill climbing comparison over seeds: the median difference and the
    Wilcoxon signed-rank test, or for 0/1 ``successes`` the difference of the success
    rates and the sign test (the exact McNemar test on the seeds where they differ)."""
    c = paired_comparison(np.asarray(a, float), np.asarray(b, float), statistic="mean" if successes else "median",
                          test="sign" if successes else "wilcoxon")
    return {"effect": c.effect, "ci95": list(c.ci), "test": c.test, "p": c.p_value, "n": c.n}


def _mean_fall_rate(h: dict) -> float:
    w = np.diff(h["evaluations"], prepend=0.0)
    return float(np.sum(h["fall_rate"] * w) / np.sum(w))


def _recorded(best_path: Path, algorithm: str, every_s: float = 0.05):
    """(model, task, recording) of one best genome re-simulated, a frame every ``every_s``
    seconds (the recording's time, q, points, links and torque)."""
    from evohum.physics.model import load_model
    from evohum.physics.scenario import Scenario
    from evohum.physics.simulator import Simulator
    from evohum.run.replay import open_best

    opened = open_best(best_path, algorithms=[algorithm])
    task, physics, genome = opened.task, opened.physics, opened.genome(algorithm)
    model = load_model()
    with Simulator(Scenario.of_task(model, task, physics), workers=1) as sim:
        every = max(1, int(round(every_s / physics.dt)))
        rec = sim.run_genomes(genome[None], record_every=every).recordings[0]
    return model, task, rec


def _trunk_pitch_course(best_path: Path, algorithm: str) -> dict | None:
    """Trunk pitch (deg, + = back) over the motion of one best genome, re-simulated."""
    model, _, rec = _recorded(best_path, algorithm)
    q = rec["links"][:, model.link_names.index("torso"), 3:]
    w, x, y, z = q.T
    pitch = np.degrees(np.arctan2(-(2 * (x * z + w * y)), 1 - 2 * (x * x + y * y)))
    final = float(pitch[-1])
    i_min = int(np.argmin(pitch))
    return {"most_forward_deg": float(pitch[i_min]), "at_s": float(rec["time"][i_min]), "final_deg": final,
            "forward_then_back": bool(pitch[i_min] < -5.0 and final > 5.0 and i_min < len(pitch) - 1)}


#: C1's course, in the paper's words "the robot bends its knees while raising its legs
#: ... and then finally stretches its knees": the knees bend when, while the legs rise,
#: they flex more than this beyond their start (standby) angle, and stretch when they
#: end more than this straighter than their largest bend in the rise (deg).
KNEE_MARGIN_DEG = 5.0


def knee_course(best_path: Path, algorithm: str) -> dict | None:
    """Knee flexion (deg, mean of both knees) while the ankles rise and at the end, in one
    best genome's re-simulated motion. The rise is where the ankles' mean altitude goes
    from 20 % to 80 % of its way from the start to the end of the motion."""
    model, task, rec = _recorded(best_path, algorithm)
    knees = [model.joint_names.index(j) for j in ("right_knee", "left_knee")]
    flexion = np.degrees(np.abs(rec["q"][:, knees]).mean(axis=1))
    start = float(np.degrees(np.abs(model.standby[knees]).mean()))
    ankles = [list(task.points).index(p) for p in ("right_ankle", "left_ankle")]
    z = rec["points"][:, ankles, 2].mean(axis=1)
    rise = z[-1] - z[0]
    if rise <= 0.05:  # m: the legs did not go up
        return None
    i0 = int(np.argmax(z >= z[0] + 0.2 * rise))
    i1 = int(np.argmax(z >= z[0] + 0.8 * rise))
    during = float(flexion[i0:i1 + 1].max())
    final = float(flexion[-1])
    bends = during > start + KNEE_MARGIN_DEG
    stretches = final < during - KNEE_MARGIN_DEG
    return {"rise_s": [float(rec["time"][i0]), float(rec["time"][i1])], "knee_start_deg": start,
            "knee_bend_during_rise_deg": during, "knee_bend_final_deg": final, "bends": bool(bends),
            "stretches": bool(stretches), "bend_then_stretch": bool(bends and stretches)}


def held(entry: dict, verdict: str) -> bool:
    """Does a best (its ``metrics`` and ``fell``) hold the behaviour ``verdict``? A best
    that fell never does."""
    return bool(entry["metrics"].get(verdict)) and not entry["fell"]


def exact_replay(best_json: Path, algorithm: str, verdict: str, model=None) -> dict:
    """``algorithm``'s best of a best.json replayed in the exact capped solution
    (:func:`evohum.run.replay.exact_scores`: no welds within effort). Returns ``fell``,
    ``verdict`` (:func:`held` there) and ``fitness``."""
    from evohum.run.replay import exact_scores

    got = exact_scores(best_json, algorithm, model)
    return {"fell": got["fell"], "verdict": held(got, verdict), "fitness": got["fitness"]}


def _exact(runs, algorithm: str, verdict: str) -> dict:
    """The behaviour verdicts of ``algorithm``'s bests replayed in the exact capped
    solution: ``ok`` (per seed), their :func:`success_rate` and the seeds whose verdict
    or fall differs from the stored one."""
    ok, differs = [], []
    for r in runs:
        got = exact_replay(r.run.out / BEST, algorithm, verdict)
        stored = r.best[algorithm]
        ok.append(got["verdict"])
        if got["verdict"] != held(stored, verdict) or got["fell"] != bool(stored["fell"]):
            differs.append({"seed": r.run.job.seed, "verdict": got["verdict"], "fell": got["fell"],
                            "fitness": got["fitness"], "stored_fitness": float(stored["fitness"])})
    return {"ok": ok, "rate": success_rate(ok), "differs": differs}


def analyse(study: str | Path, *, course: bool = True, exact: bool = False) -> dict:
    """The claims' evidence per (variant, task) of a study directory. ``exact``: also
    count C1/C2/K1 in the exact capped solution (v3 physics only; ValueError else)."""
    study = Path(study)
    spec, results = _runs(study)
    if GA not in spec.algorithms:
        raise ValueError(f"{study}: the claims are the GA's, and this study ran {', '.join(spec.algorithms)} only")
    both = HC in spec.algorithms
    wanted = {GA, HC} if both else {GA}
    groups: dict[tuple[str, str], list] = {}
    for r in results:
        if set(r.best) >= wanted:
            groups.setdefault((r.run.job.variant, r.run.task_id), []).append(r)
    out = []
    for (variant, task_id), runs in groups.items():
        runs.sort(key=lambda r: r.run.job.seed)
        name = parse_task_id(task_id)[0]
        ga = [r.best[GA] for r in runs]
        entry = {"variant": variant, "task": task_id, "seeds": [r.run.job.seed for r in runs],
                 "algorithms": sorted(wanted)}
        verdict = BEHAVIOUR_VERDICTS.get(name)
        if verdict:
            ga_ok = [held(b, verdict) for b in ga]
            entry["success"] = {"verdict": verdict, GA: success_rate(ga_ok)}
            if exact:
                entry["success_exact"] = {alg: _exact(runs, alg, verdict) for alg in sorted(wanted)}
        if name == "handstand" and course:
            entry["C1_course"] = [c for c in (knee_course(r.run.out / BEST, GA)
                                              for r in runs if r.best[GA]["metrics"].get("handstand")
                                              and not r.best[GA]["fell"]) if c]
        if name == "limbo" and course:  # only a limbo that stays up says anything about its course
            entry["C6_course"] = [c for c in (_trunk_pitch_course(r.run.out / BEST, GA)
                                              for r in runs if not r.best[GA]["fell"]) if c]
            entry["C6_stable_bests"] = sum(not r.best[GA]["fell"] for r in runs)
        bests = {GA: ga} if not both else {GA: ga, HC: [r.best[HC] for r in runs]}
        if name == "kick":
            distance = {alg: [float(b["metrics"]["ball_forward_cm"]) for b in of] for alg, of in bests.items()}
            entry["K_distance_cm"] = {alg: {"median": float(np.median(d)), "ci95": list(bootstrap_ci(d, np.median))}
                                      for alg, d in distance.items()}
            if both:
                entry["K_distance_cm"]["paired_ga_minus_hc"] = paired(distance[GA], distance[HC])
        if not both:  # nothing to compare the GA with
            out.append(entry)
            continue
        hc = bests[HC]
        if verdict:
            hc_ok = [held(b, verdict) for b in hc]
            entry["success"].update(hillclimb=success_rate(hc_ok), paired=paired(ga_ok, hc_ok, successes=True))
            if exact:
                ex = entry["success_exact"]
                ex["paired"] = paired(ex[GA]["ok"], ex[HC]["ok"], successes=True)
        h_ga = [r.history[GA] for r in runs]
        h_hc = [r.history[HC] for r in runs]
        entry["C5_fall_rate"] = {"ga_mean": float(np.mean([_mean_fall_rate(h) for h in h_ga])),
                                 "hillclimb_mean": float(np.mean([_mean_fall_rate(h) for h in h_hc])),
                                 "paired_ga_minus_hc": paired([_mean_fall_rate(h) for h in h_ga],
                                                               [_mean_fall_rate(h) for h in h_hc])}
        if name == "handstand":
            last = [last_improvement(h["best_so_far"]) for h in h_hc]
            entry["C3_hillclimb"] = {"last_improvement_generation": last, "median": float(np.median(last)),
                                     "best_stable": success_rate([not b["fell"] for b in hc]),
                                     "best_jumped": success_rate([bool(b["metrics"].get("jumped")) for b in hc])}
        if name == "limbo":
            n = min(len(h["best_so_far"]) for h in h_ga + h_hc)
            at = min(20, n - 1)
            d_at = [g["best_so_far"][at] - c["best_so_far"][at] for g, c in zip(h_ga, h_hc)]
            d_end = [g["best_so_far"][n - 1] - c["best_so_far"][n - 1] for g, c in zip(h_ga, h_hc)]
            entry["C4_ga_minus_hc"] = {"generation": at, "at_generation": paired(d_at, np.zeros(len(d_at))),
                                       "at_end": paired(d_end, np.zeros(len(d_end)))}
        out.append(entry)
    return {"study": str(study), "groups": out}


def direction_verdict(p: dict, positive_means: str, negative_means: str) -> str:
    """A direction only where both the bootstrap interval excludes 0 and the paired
    test rejects no difference at the 5 % level (with few seeds the bootstrap interval
    collapses: one pair gives a zero-width interval, never evidence)."""
    lo, hi = p["ci95"]
    if p.get("p") is None or not p["p"] < 0.05:
        return "inconclusive"
    if lo > 0:
        return positive_means
    if hi < 0:
        return negative_means
    return "inconclusive"


def _jumps(c3: dict) -> str:
    j = c3.get("best_jumped")
    return f", reached by a jump (a flight beyond the task's limit) in {j['k']}/{j['n']}" if j and j["k"] else ""


def _kick_lines(g: dict) -> list[str]:
    """The K1 distance rows, and K2 when both algorithms ran."""
    k, lines = g["K_distance_cm"], []
    for alg in (a for a in (GA, HC) if a in k):
        lines.append(f"| K1 ({alg}) | the ball's forward travel: median {k[alg]['median']:.0f} cm "
                     f"[{k[alg]['ci95'][0]:.0f}, {k[alg]['ci95'][1]:.0f}] | (the kick needs >= 100 cm) |")
    if "paired_ga_minus_hc" in k:
        d, p = g["success"]["paired"], k["paired_ga_minus_hc"]
        lines.append(f"| K2 | GA - HC kick rate {100 * d['effect']:.0f} points [{100 * d['ci95'][0]:.0f}, "
                     f"{100 * d['ci95'][1]:.0f}], sign test p = {d['p']:.3g}; distance median {p['effect']:.0f} cm "
                     f"[{p['ci95'][0]:.0f}, {p['ci95'][1]:.0f}], p = {p['p']:.3g} | rate: "
                     f"{direction_verdict(d, 'GA ahead', 'HC ahead')}; distance: "
                     f"{direction_verdict(p, 'GA ahead', 'HC ahead')} |")
    return lines


def _success_verdict(r: dict) -> str:
    """The rule for a success rate: reproduced when its Wilson interval lies at or above
    50 %, not reproduced when below, else inconclusive."""
    return "reproduced" if r["wilson95"][0] >= 0.5 else "not reproduced" if r["wilson95"][1] < 0.5 else "inconclusive"


def _exact_lines(g: dict) -> list[str]:
    """C1/C2/K1 counted in the exact capped solution, and the seeds that differ."""
    claim = {"handstand": "C1", "limbo": "C2", "kick": "K1"}[parse_task_id(g["task"])[0]]
    lines = []
    for alg in (a for a in (GA, HC) if a in g["success_exact"]):
        e = g["success_exact"][alg]
        r = e["rate"]
        diff = "; ".join(f"seed {d['seed']}: {'holds' if d['verdict'] else 'fails'}"
                         f"{', falls' if d['fell'] else ''} (F = {d['fitness']:.2f}, stored {d['stored_fitness']:.2f})"
                         for d in e["differs"]) or "none"
        lines.append(f"| {claim} ({alg}, exact capped solution) | {g['success']['verdict']}: {r['k']}/{r['n']} seeds, "
                     f"Wilson 95 % [{r['wilson95'][0]:.2f}, {r['wilson95'][1]:.2f}]; bests that differ from the "
                     f"stored verdict or fall: {diff} | {_success_verdict(r)} |")
    if "paired" in g["success_exact"]:
        d = g["success_exact"]["paired"]
        lines.append(f"| {claim} (GA - HC, exact capped solution) | success rate {100 * d['effect']:.0f} points "
                     f"[{100 * d['ci95'][0]:.0f}, {100 * d['ci95'][1]:.0f}], sign test p = {d['p']:.3g} | "
                     f"{direction_verdict(d, 'GA ahead', 'HC ahead')} |")
    return lines


def markdown(report: dict) -> str:
    lines = [f"# Claims of the paper, tested on `{report['study']}`", ""]
    for g in report["groups"]:
        lines += [f"## {g['variant']}: {g['task']} (seeds {', '.join(map(str, g['seeds']))})", "",
                  "| claim | evidence | verdict |", "|---|---|---|"]
        if "success" in g:
            s = g["success"]
            for alg in (a for a in (GA, HC) if a in s):
                r = s[alg]
                claim = {"handstand": "C1", "limbo": "C2", "kick": "K1"}[parse_task_id(g["task"])[0]]
                lines.append(f"| {claim} ({alg}) | {s['verdict']}: "
                             f"{r['k']}/{r['n']} seeds, Wilson 95 % [{r['wilson95'][0]:.2f}, {r['wilson95'][1]:.2f}] | "
                             f"{_success_verdict(r)} |")
        if "success_exact" in g:
            lines += _exact_lines(g)
        if "K_distance_cm" in g:
            lines += _kick_lines(g)
        if "C1_course" in g and not g["C1_course"]:
            lines.append("| C1 (course) | no GA best is a handstand whose legs rise, so there is no course to look at "
                         "| not testable |")
        if g.get("C1_course"):
            cs = g["C1_course"]
            k = sum(c["bend_then_stretch"] for c in cs)
            lines.append(f"| C1 (course) | GA handstands whose knees bend while the legs rise (beyond their start "
                         f"angle {cs[0]['knee_start_deg']:.0f}° by > {KNEE_MARGIN_DEG:.0f}°: "
                         f"{sum(c['bends'] for c in cs)}/{len(cs)}) and then stretch (end > {KNEE_MARGIN_DEG:.0f}° "
                         f"straighter: {sum(c['stretches'] for c in cs)}/{len(cs)}), both: {k}/{len(cs)}; largest bend "
                         f"in the rise median {np.median([c['knee_bend_during_rise_deg'] for c in cs]):.0f}°, at the end "
                         f"{np.median([c['knee_bend_final_deg'] for c in cs]):.0f}° | "
                         f"{'observed' if k * 2 > len(cs) else 'not observed'} in most seeds |")
        if "C3_hillclimb" in g:
            c = g["C3_hillclimb"]
            fewer = ""
            if "success" in g:
                s, d = g["success"], g["success"]["paired"]
                fewer = (f"handstand GA {s[GA]['k']}/{s[GA]['n']}, HC {s[HC]['k']}/{s[HC]['n']}; "
                         f"GA - HC success rate {100 * d['effect']:.0f} points [{100 * d['ci95'][0]:.0f}, "
                         f"{100 * d['ci95'][1]:.0f}], sign test p = {d['p']:.3g}; ")
                fewer_verdict = f"HC succeeds less often: {direction_verdict(d, 'reproduced', 'reversed')}; "
            else:
                fewer_verdict = ""
            lines.append(f"| C3 | {fewer}hill climbing's last improvement at generation {c['median']:.0f} (median; "
                         f"{c['last_improvement_generation']}); its best stable in {c['best_stable']['k']}/"
                         f"{c['best_stable']['n']}{_jumps(c)} | {fewer_verdict}stalls early (<= generation 5): "
                         f"{'reproduced' if c['median'] <= 5 else 'not reproduced'} |")
        if "C4_ga_minus_hc" in g:
            c = g["C4_ga_minus_hc"]
            a, e = c["at_generation"], c["at_end"]
            lines.append(f"| C4 | GA - HC best-so-far at generation {c['generation']}: median {a['effect']:.2f} "
                         f"[{a['ci95'][0]:.2f}, {a['ci95'][1]:.2f}], p = {a['p']:.3g}; at the end {e['effect']:.2f} "
                         f"[{e['ci95'][0]:.2f}, {e['ci95'][1]:.2f}], p = {e['p']:.3g} | "
                         f"at gen {c['generation']}: {direction_verdict(a, 'GA leads', 'HC leads')}; end: {direction_verdict(e, 'GA leads', 'HC leads')} |")
        if "C5_fall_rate" in g:
            c5 = g["C5_fall_rate"]
            p = c5["paired_ga_minus_hc"]
            lines.append(f"| C5 | mean fall rate GA {100 * c5['ga_mean']:.0f} %, HC {100 * c5['hillclimb_mean']:.0f} %; "
                         f"GA - HC median {100 * p['effect']:.0f} points [{100 * p['ci95'][0]:.0f}, "
                         f"{100 * p['ci95'][1]:.0f}], p = {p['p']:.3g} | "
                         f"{direction_verdict(p, 'reproduced (HC falls less)', 'reversed (GA falls less)')} |")
        if "C6_stable_bests" in g and not g.get("C6_course"):
            lines.append("| C6 | no GA best stays up, so there is no limbo whose course to look at | not testable |")
        if g.get("C6_course"):
            k = sum(c["forward_then_back"] for c in g["C6_course"])
            lines.append(f"| C6 | GA bests that first bend forward (< -5°) then end leaning back (> 5°): {k}/"
                         f"{len(g['C6_course'])}; most forward pitch median "
                         f"{np.median([c['most_forward_deg'] for c in g['C6_course']]):.0f}° | "
                         f"{'observed' if k * 2 > len(g['C6_course']) else 'not observed'} in most seeds |")
        if g.get("algorithms") == [GA]:
            lines += ["", "The GA ran alone here: the claims that compare it with hill climbing (C3-C5, K2) "
                      "are not tested."]
        lines.append("")
    return "\n".join(lines) + "\n"

"""C1's course (the paper: "the robot bends its knees while raising its legs ... and then
finally stretches its knees") re-read on the bests of robot-ready runs' records, by the
claims tool's rule (:func:`evohum.analysis.claims.knee_course`, re-simulated).

    python studies/scripts/c1_course.py studies/records/confirm-robot-handstand-x1.5/*

Prints one row per run whose best holds the handstand: the rise (s), the knees' flexion at
the start, their largest during the rise and at the end (deg), and whether they bend, then
stretch; then the counts.
"""

import sys
from pathlib import Path

from evohum.analysis.claims import knee_course
from evohum.fileio import read_json_file
from evohum.search.registry import GA


def main(dirs: list[str]) -> int:
    bends = stretches = n = 0
    for d in map(Path, dirs):
        summary = read_json_file(d / "summary.json", "robot-ready summary")
        if not summary["verdicts"].get("handstand"):
            print(f"{d.name}: no handstand")
            continue
        c = knee_course(d / "best.json", GA)
        if c is None:
            print(f"{d.name}: the legs do not rise")
            continue
        n += 1
        bends += c["bends"]
        stretches += c["bend_then_stretch"]
        print(f"{d.name}: rise {c['rise_s'][0]:.1f}-{c['rise_s'][1]:.1f} s, knees {c['knee_start_deg']:.0f} -> "
              f"{c['knee_bend_during_rise_deg']:.0f} -> {c['knee_bend_final_deg']:.0f} deg; bends {c['bends']}, "
              f"then stretches {c['bend_then_stretch']}")
    print(f"the knees bend while the legs rise in {bends} of {n}; bend, then stretch in {stretches} of {n}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))

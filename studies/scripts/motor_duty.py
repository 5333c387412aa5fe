"""What each best's held pose asks of its motors, as the robot-ready run's "motor duty"
lines measure it (docs/research/robot-ready.md, H-RR24's stop): per best, the joints whose
RMS torque over the final hold is above their probable rated torque, replayed from the
best.json alone (one nominal episode each).

    python studies/scripts/motor_duty.py examples/limbo-v3-ga.json \\
        studies/records/rr-limbo-robust/robust/limbo-v3-seed*/best.json > duty.csv

Writes CSV to stdout: best, algorithm, joint, rms_hold_nm, rms_hold_smoothed_nm,
rated_nm, sign_flips_hold; a best with no joint over its rating has one row with the
joint left empty.
"""

import argparse
import csv
import sys

from evohum.analysis.validation import over_rated
from evohum.physics.model import load_model


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("best", nargs="+", help="best.json files (or examples/ files)")
    p.add_argument("--algorithm", default="ga", help="the algorithm whose genome to replay (default ga)")
    p.add_argument("--hold", type=float, default=5.0, help="the final hold's seconds (default 5, the tasks')")
    p.add_argument("--effort-scale", type=float, default=1.0, help="the motors against the HOAP-1's (default 1)")
    args = p.parse_args(argv)
    model = load_model()
    keys = ("rms_hold_nm", "rms_hold_smoothed_nm", "rated_nm", "sign_flips_hold")
    out = csv.writer(sys.stdout, lineterminator="\n")
    out.writerow(("best", "algorithm", "joint") + keys)
    for path in args.best:
        over = over_rated(path, args.algorithm, hold_seconds=args.hold, effort_scale=args.effort_scale, model=model)
        for joint, duty in sorted(over.items()) or [("", {})]:
            out.writerow([path, args.algorithm, joint] + [duty.get(k, "") for k in keys])
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``python -m evohum.robustness`` is ``evohum robustness`` (:mod:`evohum.cli.robustness`)."""

import sys

from evohum.cli.robustness import main

if __name__ == "__main__":
    sys.exit(main())

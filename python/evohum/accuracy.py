"""``python -m evohum.accuracy`` is ``evohum accuracy`` (:mod:`evohum.cli.accuracy`)."""

import sys

from evohum.cli.accuracy import main

if __name__ == "__main__":
    sys.exit(main())

"""``python -m evohum.replay`` is ``evohum replay`` (:mod:`evohum.cli.replay`)."""

import sys

from evohum.cli.replay import main

if __name__ == "__main__":
    sys.exit(main())

"""``python -m evohum.fuzz TARGET --runs N`` is ``evohum fuzz`` (:mod:`evohum.cli.fuzz`)."""

import sys

from evohum.cli.fuzz import main

if __name__ == "__main__":
    sys.exit(main())

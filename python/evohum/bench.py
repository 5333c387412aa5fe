"""``python -m evohum.bench`` is ``evohum bench`` (:mod:`evohum.cli.bench`)."""

import sys

from evohum.cli.bench import main

if __name__ == "__main__":
    sys.exit(main())

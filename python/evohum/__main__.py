"""``python -m evohum``: the ``evohum`` command (see :mod:`evohum.cli`)."""

import sys

from evohum.cli import main

if __name__ == "__main__":
    sys.exit(main())

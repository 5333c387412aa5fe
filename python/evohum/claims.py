"""``python -m evohum.claims`` is ``evohum claims`` (:mod:`evohum.cli.claims`)."""

import sys

from evohum.cli.claims import main

if __name__ == "__main__":
    sys.exit(main())

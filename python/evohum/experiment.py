"""``python -m evohum.experiment`` is ``evohum run`` (:mod:`evohum.cli.run`)."""

import sys

from evohum.cli.run import main

if __name__ == "__main__":
    sys.exit(main())

"""``python -m evohum.study`` is ``evohum study`` (:mod:`evohum.cli.study`)."""

import sys

from evohum.cli.study import main

if __name__ == "__main__":
    sys.exit(main())

"""``python -m evohum``: the ``evohum`` command (see :mod:`evohum.cli`)."""

from evohum.cli import main

raise SystemExit(main())

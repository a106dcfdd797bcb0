"""``python -m evolve ...``: the ``heteroswarm evolve`` command on its own."""

import sys

from evolve.command import main

sys.exit(main())

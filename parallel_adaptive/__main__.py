"""``python -m parallel_adaptive``: the command line (:mod:`parallel_adaptive.cli`)."""

import sys

from .cli import main

sys.exit(main())

"""Make a benchmark measure the checkout it belongs to, not an installed copy.

Run as ``python benchmarks/<script>.py``, Python puts ``benchmarks/`` first on the
path and would import ``parallel_adaptive`` from site-packages, which may be an
older ``pip install``. Importing this module first puts the repository root just
after the entries of ``PYTHONPATH``, so an explicit ``PYTHONPATH`` (for example a
worktree of an older commit, see ``profiling.py``) still wins.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

if str(ROOT) not in sys.path:
    _explicit = [entry for entry in os.environ.get("PYTHONPATH", "").split(os.pathsep) if entry]
    sys.path.insert(1 + len(_explicit), str(ROOT))

# the tests' straightforward implementations, which the benchmarks time against the package
if str(ROOT / "tests") not in sys.path:
    sys.path.append(str(ROOT / "tests"))

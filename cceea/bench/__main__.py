"""``python -m cceea.bench``: see :mod:`cceea.bench`."""

import sys

from cceea.bench.cli import main

sys.exit(main())

"""``python -m exo_log.sweep``: see :mod:`exo_log.sweep.cli`."""

import sys

from .cli import main

sys.exit(main())

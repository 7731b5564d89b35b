"""``python -m r2s2r.cli``: the same as the ``r2s2r`` command."""

import sys

from r2s2r.cli import main

sys.exit(main())

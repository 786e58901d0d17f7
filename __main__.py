"""``python -m ricl``: the ``ricl`` command."""

import sys

from ricl.verify.cli import main

sys.exit(main())

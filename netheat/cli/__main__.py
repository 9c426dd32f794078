"""``python -m netheat.cli``: the ``netheat`` command."""

import sys

from . import main

sys.exit(main())

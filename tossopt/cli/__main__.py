"""``python -m tossopt.cli``: the ``tossopt`` command."""

import sys

from . import main

sys.exit(main())

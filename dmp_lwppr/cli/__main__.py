"""``python -m dmp_lwppr.cli``: the ``dmp-lwppr`` command line."""

import sys

from dmp_lwppr.cli import main

sys.exit(main())

"""``python -m coopnav_mav.cli``: the ``coopnav`` command."""

import sys

from coopnav_mav.cli import main

sys.exit(main())

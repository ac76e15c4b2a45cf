"""``python -m circnav_phys`` is the ``circnav`` command."""

from __future__ import annotations

import sys

from .cli import main

sys.exit(main())

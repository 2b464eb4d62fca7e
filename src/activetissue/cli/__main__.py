"""``python -m activetissue.cli``."""

import sys

from activetissue.cli import main

sys.exit(main())

"""``python -m workbench ...`` is the ``workbench`` command (handy in a checkout that is not the installed one)."""

import sys

from workbench.cli import main

sys.exit(main())

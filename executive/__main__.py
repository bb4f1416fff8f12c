"""``python -m executive`` runs the groundsym command line."""

import sys

from executive.cli import main

sys.exit(main())

"""``python -m brickwork`` runs the command line."""

import sys

from brickwork.cli.main import main

sys.exit(main())

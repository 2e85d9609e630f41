"""`python -m fcuemu.groundstation` = `gcs`."""

import sys

from .cli import main

sys.exit(main())

"""`python -m groundstation` = `gcs`."""

import sys

from .cli import main

sys.exit(main())

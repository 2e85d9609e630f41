"""Make the closed-loop harness (control_harness.py, next to this file) importable under
pytest's importlib import mode."""

import os
import sys

_HERE = os.path.dirname(os.path.abspath(__file__))
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)

"""`fcuemu sim`: run the physics process alone, for custom wiring."""

from fcuemu.sim.__main__ import add_arguments, run  # noqa: F401

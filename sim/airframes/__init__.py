"""Stock airframe files (*.toml), read by sim.airframe.load_airframe. A package so that the
project's package-data rule ("*.toml") ships them in a wheel. Decisions: README.md here."""

"""The ground station's files: mission plans, parameter files, session logs and plots, the signing key."""

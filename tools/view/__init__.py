"""`fcuemu view`: a flight in 3D with time-synced plots (see README.md)."""

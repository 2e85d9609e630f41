"""groundstation: the `gcs` terminal ground station. Talks to vehicles only through MAVLink."""

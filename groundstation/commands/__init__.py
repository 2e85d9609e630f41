"""The `gcs` commands: one module per command group, the dashboard text, the interactive shell."""

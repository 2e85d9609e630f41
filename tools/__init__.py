"""Programs that orchestrate the fcu and sim processes (the `fcuemu` umbrella command)."""

"""The connection to the vehicles: transport, receiver thread, signing, subscriptions, state, statistics, tlog."""

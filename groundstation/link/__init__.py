"""The connection to the vehicles: transport, receiver thread, signing, subscriptions, vehicle state, statistics, tlog."""

"""`fcuemu soak`: fault and fuzz figures against running vehicles (RELIABILITY.md)."""

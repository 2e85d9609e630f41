"""The ULog flight log: the writer (ulog.py), what is logged (topics.py), the logger task (logger.py)."""

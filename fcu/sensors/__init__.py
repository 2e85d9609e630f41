"""Sensor data before the estimator: calibration applied (correction.py) and the calibration fits (calfit.py)."""

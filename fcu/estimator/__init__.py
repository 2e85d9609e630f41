"""State estimator: attitude (complementary filter) and position/velocity (per-axis Kalman filters)
from IMU, magnetometer, baro and GPS. A pure core; see README.md."""

from .config import EstimatorConfig
from .estimator import Estimator, EstimatorStatus
from .geo import MapProjection

__all__ = ["Estimator", "EstimatorConfig", "EstimatorStatus", "MapProjection"]

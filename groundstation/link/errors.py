"""What the link raises: it could not be opened or it broke, no (unique) vehicle, the vehicle went silent."""

from __future__ import annotations

from .transport import TransportError

LinkError = TransportError  # the link could not be opened, or broke


class NoVehicle(RuntimeError):
    """No (unique) vehicle on the link."""

    def __init__(self, message: str, vehicles=()):
        super().__init__(message)
        self.vehicles = list(vehicles)


class VehicleLost(RuntimeError):
    pass

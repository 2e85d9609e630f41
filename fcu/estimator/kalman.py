"""A small linear Kalman filter for one axis: states [position, velocity, accel bias, extra...].

Dynamics (continuous, exact when discretised over any interval):
    p' = v,  v' = a_measured - b + w_a,  b' = w_b,  extra' = w_e
The mean is propagated by the caller at IMU rate (it needs the accelerometer); the covariance is
propagated lazily, only before a measurement, over the whole elapsed interval with the exact
transition matrix and process noise of that model - so its cost scales with the measurement rate,
not the IMU rate. Several state vectors may share one covariance (north and east see the same
noise and measurements), which is why `fuse` takes a list of states and innovations.
Plain Python floats and lists: the matrices are at most 4 x 4.
"""

from __future__ import annotations


class AxisFilter:
    __slots__ = ("n", "P", "q_acc", "q_bias", "q_extra")

    def __init__(self, n: int, q_acc: float, q_bias: float, q_extra: float = 0.0):
        """`q_*` are white-noise power spectral densities: (m/s^2)^2/Hz, (m/s^3)^2/Hz, (unit)^2/Hz."""
        if n < 3:
            raise ValueError("an axis filter has at least position, velocity and bias")
        self.n = n
        self.P = [[0.0] * n for _ in range(n)]
        self.q_acc = q_acc
        self.q_bias = q_bias
        self.q_extra = q_extra

    def init(self, variances) -> None:
        """Diagonal covariance, no correlation."""
        for i, row in enumerate(self.P):
            for j in range(self.n):
                row[j] = 0.0
            row[i] = float(variances[i])

    def reset_state(self, i: int, variance: float) -> None:
        """State i was set from a measurement: uncorrelated from the others, with this variance."""
        for j, row in enumerate(self.P):
            row[i] = 0.0
            self.P[i][j] = 0.0
        self.P[i][i] = variance

    def predict(self, dt: float) -> None:
        """P <- F P F^T + Q over dt, with F = [[1, dt, -dt^2/2], [0, 1, -dt], [0, 0, 1]] (+) I."""
        if dt <= 0.0:
            return
        P = self.P
        h = -0.5 * dt * dt
        r0, r1, r2 = P[0], P[1], P[2]
        for j in range(self.n):  # rows: F P (row 0 first: it reads the old row 1)
            r0[j] += dt * r1[j] + h * r2[j]
            r1[j] -= dt * r2[j]
        for row in P:  # columns: (F P) F^T
            row[0] += dt * row[1] + h * row[2]
            row[1] -= dt * row[2]
        qa = self.q_acc
        dt2 = dt * dt
        r0[0] += qa * dt2 * dt / 3.0
        r0[1] += qa * dt2 * 0.5
        r1[0] += qa * dt2 * 0.5
        r1[1] += qa * dt
        r2[2] += self.q_bias * dt
        for i in range(3, self.n):
            P[i][i] += self.q_extra * dt

    def fuse(self, h, states, innovations, r: float, gate: float) -> bool:
        """Scalar measurement y = sum(c * x[i] for i, c in h) + noise of variance r.

        `h` is sparse: ((index, coefficient), ...). One innovation (y - h x) per state vector.
        If any innovation is outside `gate` standard deviations nothing changes and False is
        returned; otherwise every state vector is corrected with the shared gain.
        """
        P = self.P
        n = self.n
        ph = [0.0] * n  # P h^T
        for i in range(n):
            row = P[i]
            acc = 0.0
            for j, c in h:
                acc += row[j] * c
            ph[i] = acc
        s = r
        for j, c in h:
            s += ph[j] * c
        limit = gate * gate * s
        for v in innovations:
            if v * v > limit:
                return False
        inv_s = 1.0 / s
        for x, v in zip(states, innovations):
            g = v * inv_s
            for i in range(n):
                x[i] += ph[i] * g
        for i in range(n):
            row = P[i]
            ki = ph[i] * inv_s
            for j in range(n):
                row[j] -= ki * ph[j]
        return True

"""What the controller measures of the simulated world: a Measurement, never MjData.

The sensor samples the true state at every physics step (before the control acts); a
measurement delivered at time t is the newest sample taken at or before t - latency (latency
plus a uniform jitter in [0, jitter), drawn per measurement), with Gaussian noise of the stated
standard deviations on s and on the arm's joint positions (rad or m), from a seeded generator.
The joint positions are those of the sample before it (one physics step older: the arm's
kinematics the feed-forward uses are those MuJoCo leaves in MjData after a step, computed at the
step's start), so every Measurement carries both timestamps."""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Measurement:
    """What the controller receives at one control tick."""

    t: float  # when the controller receives it (its clock; s)
    s: float  # the measured object coordinate (rad or m)
    t_s: float  # when s was taken (s): t - t_s is the latency
    q_r: np.ndarray  # the arm's measured joint positions (scene order; rad or m)
    t_q: float  # when q_r was taken (s)


class Sensor:
    """Samples of the true state (s and the arm's joints at the given qpos addresses) and the
    measurements made of them."""

    def __init__(self, s_adr, q_adr, latency=0.0, jitter=0.0, noise_s=0.0, noise_q=0.0, seed=0):
        self.s_adr, self.q_adr = s_adr, q_adr
        self.latency, self.jitter, self.noise_s, self.noise_q = latency, jitter, noise_s, noise_q
        self.rng = np.random.default_rng(seed)
        self.t, self.s, self.q = [], [], []
        self.log = []  # per measurement: (t, t_s, s measured, s true, t_q, q_r measured, q_r true)

    def sample(self, d):
        """the true state now (called at every physics step, before the control acts)"""
        self.t.append(d.time)
        self.s.append(float(d.qpos[self.s_adr]))
        self.q.append(d.qpos[self.q_adr].copy())

    def _delay(self):
        if self.jitter > 0:
            return self.latency + self.jitter * float(self.rng.random())
        return self.latency

    def measure(self, t):
        """the Measurement delivered at time t"""
        j = len(self.t) - 1
        delay = self._delay()
        if delay > 0:
            while j > 0 and self.t[j] > t - delay + 1e-12:
                j -= 1
        i = max(j - 1, 0)
        s, q = self.s[j], self.q[i]
        s_m = s + float(self.rng.normal(0.0, self.noise_s)) if self.noise_s > 0 else s
        q_m = q + self.rng.normal(0.0, self.noise_q, len(q)) if self.noise_q > 0 else q
        self.log.append((t, self.t[j], s_m, s, self.t[i], q_m, q))
        return Measurement(t, s_m, self.t[j], q_m, self.t[i])

    def records(self):
        """the measurements as arrays: t, t_s, s, s_true, t_q, q_r, q_r_true"""
        keys = ("t", "t_s", "s", "s_true", "t_q", "q_r", "q_r_true")
        if not self.log:
            return {k: np.zeros(0) for k in keys}
        return {k: np.array([row[n] for row in self.log]) for n, k in enumerate(keys)}

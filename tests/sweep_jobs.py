"""Job functions for tests/test_sweep.py (module level: Dask's workers import them by name)."""

import os

import numpy as np

CALLS = []  # the serial run's calls, in this process


def oscillator(job):
    """A damped oscillator from x = 1 under seeded force noise (explicit Euler, 2,000 steps of
    1 ms): passed when |x| ends below job["tol"]. Deterministic for a job (its seed)."""
    CALLS.append(job)
    rng = np.random.default_rng(job["seed"])
    x, v, k, c = 1.0, 0.0, job["stiffness"], job["damping"]
    for _ in range(2000):
        v += (-k * x - c * v + job["noise"] * rng.standard_normal()) * 1e-3
        x += v * 1e-3
    return {"passed": bool(abs(x) < job["tol"]), "x_end": x, "pid": os.getpid()}


def failing(job):
    """Raises for odd jobs (an error is that job's result)."""
    if job["i"] % 2:
        raise ValueError(f"world {job['i']} cannot be built")
    return {"passed": True}

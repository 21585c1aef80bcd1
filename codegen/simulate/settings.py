"""Engine and servo settings of a rollout, and the neighbourhood of them a plan must pass under."""

from dataclasses import dataclass, asdict


# ----------------------------------------------------------------- settings
@dataclass
class Settings:
    """Engine and servo settings.  Gains are per joint type; kv comes from
    the damping ratio zeta and the joint's own inertia at the start (the arm
    alone): kv = 2 zeta sqrt(kp I)."""

    timestep: float = 1e-3  # s
    # contact compliance: MuJoCo's solref time constant (smaller is stiffer; >= 2
    # timesteps) and solimp: impedance from 0 at first touch to 0.95 at a penetration
    # of solimp_width (a hard onset, d0 = 0.95, makes the wedged block chatter:
    # one-step impulses of ~100 N at every contact; docs/simulation.md)
    solref_timeconst: float = 0.01  # s
    solref_dampratio: float = 1.0
    solimp_width: float = 0.002  # m
    solimp_d0: float = 0.0  # impedance at first touch (0.95: the hard onset, for comparison)
    impratio: float = 10.0
    cone: str = "elliptic"
    integrator: str = "implicitfast"
    kp_prismatic: float = 2e4  # N/m
    kp_revolute: float = 1e4  # N m/rad
    zeta: float = 1.0
    force_limit: float = 500.0  # N (prismatic joints)
    torque_limit: float = 500.0  # N m (revolute joints)
    link_mass: float = 0.5  # kg per arm link
    gravity_compensation: bool = True
    radius: float = 0.002  # m: rounded environment points and arm tips
    depth: float = 0.1  # m: half-depth of the object and the capsules across the plane
    hold: float = 0.5  # s: end state held after the plan
    record_every: int = 1  # record every n-th step


def neighbourhood(base=None, timesteps=(1e-3, 5e-4), stiffness=((0.01, 0.002), (0.005, 0.001)), gains=(0.5, 2.0)):
    """The engine and servo settings a plan must pass under: every timestep x
    every contact stiffness (solref time constant, solimp width) x every
    servo gain factor (both kp scaled; kv follows from zeta)."""
    base = base or Settings()
    out = []
    for dt in timesteps:
        for tc, wd in stiffness:
            for g in gains:
                d = asdict(base)
                d.update(
                    timestep=dt,
                    solref_timeconst=tc,
                    solimp_width=wd,
                    kp_prismatic=base.kp_prismatic * g,
                    kp_revolute=base.kp_revolute * g,
                )
                out.append(Settings(**d))
    return out


def label(st, base=None):
    """A short name of a setting: dt, contact time constant, gain factor."""
    base = base or Settings()
    return f"dt={1e3 * st.timestep:g}ms tc={1e3 * st.solref_timeconst:g}ms gain={st.kp_revolute / base.kp_revolute:g}"

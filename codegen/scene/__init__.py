"""The scene file and its validation: reading TOML (scene), its plain data (data), the checks of
its values (checks), expressions (expr), names and the measured reserved names (names, reserved),
bounded-cost numbers (numeric), the robot's limits, path waypoints and the [uncertainty] table
(limits, waypoints, uncertainty), and the rounding scales of the path check (rounding).

May import: contactgen.errors, contactgen.budget, contactgen.resources and its own modules; nothing
of derive, emit, api, simulate or cli (a scene is data, read before anything is derived).
"""

"""The derivation (SymPy): contact kinematics (kinematics), the path q(s) (path, numik, numpose),
friction cones (cones), phase terms (phase), reach and joint limits at generation (reach,
limits_check), the arm's dynamics (dynamics), and the pipeline that runs them (pipeline).

May import: contactgen.scene, contactgen.errors, contactgen.budget, contactgen.resources and its
own modules; nothing of emit, api, simulate or cli.
"""

"""Emission: the derivation as data for the templates (emit, blocks), the one C printer (printer),
the numeric IK's and the limits' C (numik_c, limits_emit), and writing output that never
removes what contactgen did not write (output).

May import: contactgen.derive, contactgen.scene, contactgen.errors, contactgen.budget,
contactgen.resources and its own modules; nothing of api, simulate or cli.
"""

"""The Python API: contactgen.build / load and Scene (api), compiling and declaring the C (native),
its results and Plan (results), the private build cache (cache), saved plans (planfile), the
tracking controller (track), robust bounds (robust) and sweeps over many jobs (sweep).

May import: contactgen.emit, contactgen.derive, contactgen.scene, contactgen.errors,
contactgen.budget, contactgen.resources and its own modules; nothing of simulate or cli.
"""

"""Visualisation: meshcat scenes and animations (:mod:`.meshcat_scene`), c-space plots (:mod:`.plots`),
generated geometry of screw models (:mod:`.geometry`).

Nothing is imported here, so that ``import pinlocal`` never loads meshcat or matplotlib.
"""

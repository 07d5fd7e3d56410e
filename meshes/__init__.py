"""Silo cross-sections a config can name (``silo.geometry``).

Each ``NAME.toml`` gives ``floor = [[x/L, y/L], ...]``, the vertices of the
silo floor (piecewise linear, x/L rising from 0 at the wall to 1 at the pour
point).  The deposit mesh is masked below the floor and the initial surface
is the floor.  Installed as the package data ``fipy_granular.meshes``.
"""

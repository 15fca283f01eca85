"""Problems built on the core (:mod:`ocp.core`, :mod:`ocp.verify`, :mod:`ocp.drive`).

:mod:`ocp.problems.launch`: the standing start.  A lap-time problem or a
controller (a receding-horizon loop around :class:`ocp.core.CoreSolver`)
would be a folder here too.
"""

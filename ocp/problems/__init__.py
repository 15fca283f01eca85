"""The problems, one folder each, on the layers :mod:`ocp.core`, :mod:`ocp.verify` and
:mod:`ocp.drive`.

- :mod:`ocp.problems.launch`: the standing start, on the three layers only;
- :mod:`ocp.problems.braking`: the quarter car's minimum-distance stop;
- :mod:`ocp.problems.two_track_braking`: the two-track vehicle's stop;
- :mod:`ocp.problems.lane_change`: the ISO 3888-2 double lane change.

The braking problems and the lane change still build their own structured
Radau NLP (on the core's mesh and Radau interval, :mod:`ocp.core.transcription`,
and, for the two-track vehicle, its scaled model :mod:`ocp.core.two_track`)
rather than the core's transcription; their searches (starts, meshes, the
wall-time budget, the attempts) run on :mod:`ocp.drive.search`.  No problem imports another:
``tmeasy braking --vehicle two-track`` finds :mod:`ocp.problems.two_track_braking.cli`
through the entry point group ``tmeasy.braking_vehicles`` (pyproject.toml).
What each takes from the layers is listed in its package's docstring.  A lap-time
problem would be a folder here too.
"""

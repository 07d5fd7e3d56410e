"""Running configured models: the time controller, the job, progress, reports, sweeps.

- :mod:`.controller` - the one owner of time (frames in simulated time,
  handlers in wall time, a stop flag); it knows no model; :mod:`.drive` - the models'
  short ``run(until, every)`` on it, in the configs' limits;
- :mod:`.job` - a configured run into an output directory (checkpoints,
  signals, results, pictures); :mod:`.resume` - its checkpoint meta, read back
  untrusted; :mod:`.progress` - what it says while it runs;
- :mod:`.report` - ``--dry-run`` and ``info``; :mod:`.sweep` - parameter
  studies on Dask (:mod:`.sweep_control` - its signals, workers and progress).
"""

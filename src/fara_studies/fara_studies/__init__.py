"""The offline closed loop and the studies: what the paper's claims are worth, run by run, with
no ROS (``fara offline``, ``fara study``).

The loop (:mod:`.closed_loop`, compiled whole in :mod:`.loop_kernel`) steps the same plant,
observer and law kernels as the nodes, in the same order; a run's configuration is read from the
suite's parameter files (:mod:`.config_files`, :mod:`.run_config`). The studies
(:mod:`.studies`) are lists of seeded :class:`~fara_studies.run.RunSpec`, executed by
:mod:`.runner` on local processes or a Dask cluster, and reported from their records.
"""

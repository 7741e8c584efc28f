"""Where a study's stages run: ``local`` (a thread pool on this machine) or ``slurm``
(one batch job per stage, chained with ``--dependency=afterok``).

Both go through :mod:`shearbox.run.stages`, which runs the library's stage
functions (``shearbox.run.study.pack_specimen``, ``run_compaction``, ``run_shear``) under a
file lock on the stage folder, so that a run folder shared by several processes or jobs
never runs one stage twice. :mod:`shearbox.run.jobs` keeps the SLURM job ids of a run
folder (``DIR/slurm.json``); :mod:`shearbox.run.overview` is what ``shearbox status``
shows, whatever ran the stages.
"""

EXECUTORS = ("local", "slurm")

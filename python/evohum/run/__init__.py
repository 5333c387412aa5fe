"""The run layer: a run's configuration (:mod:`.options`), the experiment loop with its
checkpoints (:mod:`.experiment`), the run directory's files and figures
(:mod:`.results`), and the replay of a stored best (:mod:`.replay`)."""

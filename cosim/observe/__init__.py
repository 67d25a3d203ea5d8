"""Observers against references: truth files from CFD (:mod:`~cosim.observe.truth`), replaying
observers on them offline (:mod:`~cosim.observe.replay`, ``slosh-cosim observe``), and the
paper's Fig. 12 fusion comparison (:mod:`~cosim.observe.fig12`)."""

"""The sweep layer: many runs of one scenario over a grid of gains or Monte-Carlo draws of the
plant, executed on Dask (docs/sweeps.md).  Between the stability and the command-line layers:

- rrarm.sweep.spec: the sweep file (pydantic, unknown keys are errors) and SweepError;
- rrarm.sweep.paths: dotted paths into a scenario's data (``plant.params.m2``, ``events[0].mass``);
- rrarm.sweep.plan: the runs (expansion, draws from one seeded generator, checks, chunks);
- rrarm.sweep.execute: one run (run_one), chunks of runs on a Dask cluster, resume;
- rrarm.sweep.table, rrarm.sweep.figures: the results table and its figures;
- rrarm.sweep.folder: the output folder (rrfiles.outdir's rules, chunks written atomically)."""

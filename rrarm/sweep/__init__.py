"""The sweep layer: many runs of one scenario over a grid of gains or Monte-Carlo draws of the
plant, executed on Dask (docs/sweeps.md).  Between the stability and the command-line layers:

- rrarm.sweep.spec: the sweep file (pydantic, unknown keys are errors) and SweepError;
- rrarm.scenario.paths (the layer below): dotted paths into a scenario's data (``plant.params.m2``,
  ``events[0].mass``) and the overrides applied by them;
- rrarm.sweep.plan: the runs (expansion, draws from one seeded generator, checks, chunks);
- rrarm.sweep.inputs: the digests of what the runs depend on (what --resume checks);
- rrarm.sweep.metric_check: metric names against what the base's runs have (a preview);
- rrarm.sweep.execute: one run (run_one), chunks of runs on a Dask cluster, resume;
- rrarm.sweep.table, rrarm.sweep.figures: the results table and its figures;
- rrarm.sweep.binned: the table by one input in bins (medians, paired counts, statements);
- rrarm.sweep.report: the docs' sweep numbers regenerated from the tables;
- rrarm.sweep.folder: the output folder (rrfiles.outdir's rules, chunks written atomically)."""

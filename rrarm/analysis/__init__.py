"""The analysis layer: metrics, the paper's claims, expectations, figures and the run's output
files.  It registers the functions behind SimResult.metrics() and .plot() with the simulation
layer below (rrarm.sim.result.register_analysis)."""
from rrarm.sim.result import register_analysis


def _metrics(result, **kwargs) -> dict:
    from rrarm.analysis.metrics import metrics, switch_times_of
    if "switch_times" not in kwargs and "reference" in result.meta:
        kwargs["switch_times"] = switch_times_of(result.meta["reference"], float(result.t[-1]))
    return metrics(result, **kwargs)


def _figures(result) -> dict:
    from rrarm.analysis.plots import figures_for
    return figures_for(result)


register_analysis(metrics=_metrics, figures=_figures)

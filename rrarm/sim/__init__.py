"""The simulation layer: plants, references, the compiled closed loop, simulate(), SimResult and
the run limits.  Imports the model and control layers only.

``rrarm.sim.simulate_batch`` (rrarm.sim.batch) runs N parameter sets of one closed-loop structure
at once; it is imported on first use, so that importing a submodule stays cheap."""


def __getattr__(name: str):
    if name == "simulate_batch":
        from rrarm.sim.batch import simulate_batch
        return simulate_batch
    raise AttributeError(f"module 'rrarm.sim' has no attribute {name!r}")

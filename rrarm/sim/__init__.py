"""The simulation layer: plants, references, the compiled closed loop, simulate(), SimResult and
the run limits.  Imports the model layer only."""

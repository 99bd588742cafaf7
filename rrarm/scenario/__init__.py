"""The scenario layer: the schema of scenario files (pydantic; the files are read by rrfiles.yaml12)
and running a scenario.  Imports the control, simulation and model layers."""

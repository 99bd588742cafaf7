"""The scenario layer: the schema of scenario files (pydantic), their YAML loader, and running a
scenario.  Imports the control, simulation and model layers."""

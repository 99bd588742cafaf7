"""Spatial serial chains (docs/spatial.md): DH tables (robots/*.yaml with `dh:`) and URDF files in,
the same generated folder out as the planar robots (derive/pipeline.py), built as CasADi SX."""

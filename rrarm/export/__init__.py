"""Standalone C99 controllers (rrarm-export, docs/sampled.md): the controller's step of the
sampled-data loop, its parameters and states, as a library with no dependency but libm."""

"""How rrarm's tools read their input files and write their output folders -- one implementation
for the build-time tool rrarm-derive (derive/) and the runtime's rrarm-sim and rrarm-sweep (rrarm/),
which may not import each other (docs/design.md §1).  Standard library and PyYAML only.

- yaml12: YAML read as YAML 1.2 reads numbers, duplicate keys and size limits refused, files read
  with a bound (regular files only);
- outdir: the output-folder rules (a marker listing the files a tool wrote; only a tool's own
  folder or an empty one is replaced; a hidden stage swapped into place under a lock);
- interrupts: SIGINT, SIGTERM and SIGHUP as exceptions, so every exit path cleans up.
"""

"""The command lines: rrarm-sim (cli/sim.py) and rrarm-verify (cli/verify.py), with the output
folder rules (outdir.py) and signal handling (interrupts.py)."""

"""The command lines: rrarm-sim (cli/sim.py), rrarm-verify, rrarm-tune and rrarm-sweep; the output
folder rules and signal handling they share with rrarm-derive are rrfiles.outdir and rrfiles.interrupts."""

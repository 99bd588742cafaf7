"""rrarm-verify [SCENARIO.yaml]: stability certificates of a scenario's controllers
(rrarm.stability.verify) printed as a table.

For each controller of the scenario: the Lyapunov certificate that derive/certificates/ proved
symbolically (read from generated/rr/certificates.json -- the runtime never imports sympy): V, the
derived Vdot, whether the identity Vdot == expected holds exactly, and every condition of the
certificate evaluated with the scenario's numbers (gains, the plant's parameters in every phase
between payload events, the controller's model).  For the hybrid PID + MRAC and the linear-plant
MRAC it adds the hyperstability conditions (paper VII.A, eq. 26): rrarm.stability.positive_real
on the MRAC error block and on the hybrid error model of each joint (rrarm.stability.linear).  Without a
file: every certificate of generated/rr/certificates.json, with its symbolic verdicts.

Exit codes: 0 every certificate holds and every condition is met; 1 not certified (a certificate
is refused, a condition is not met, or there is no certificate for a controller); 2 bad input (a
scenario file that does not load -- rrarm's one-line ScenarioError message, a plant or belief whose
parameters are not physical among them (rrarm.model.physical) -- a robot folder that fails its
checks, or a missing or stale generated/rr/certificates.json).  A failing hyperstability
condition of a hybrid scenario is a failure (exit 1), not a warning: the paper's hybrid claim
does not follow for it, so the scenario is not certified.  rrarm-sim only warns (``verify_warning``).

    checks = verify_scenario(rrarm.load_scenario("scenarios/pd.yaml"))
    all(c.ok for c in checks)
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

# The certificates and the checks (numpy, scipy, control) are imported inside the functions, after
# main() has installed the signal handlers: a Ctrl-C during start-up is then one line too.

EXIT_OK, EXIT_NOT_CERTIFIED, EXIT_BAD_INPUT = 0, 1, 2


# -- the table ---------------------------------------------------------------------------------------
def _yes(v) -> str:
    return {True: "yes", False: "no", None: "-"}[v]


def _console():
    import os

    from rich.console import Console

    class _Console(Console):
        def on_broken_pipe(self) -> None:
            # rich exits with status 1 when the reader goes away (`rrarm-verify | head`), which is
            # this command's "not certified": go quiet instead and let the verdict decide the status.
            from rrarm.cli.streams import silence_stdout
            self.quiet = True
            silence_stdout()

    width = None if sys.stdout.isatty() else int(os.environ.get("COLUMNS", 200))
    return _Console(width=width, highlight=False, markup=False)


def _row(table, *cells):
    """Cells as plain Text: the records contain brackets that rich would read as markup."""
    from rich.text import Text
    table.add_row(*(Text(str(c)) for c in cells))


def render_scenario(checks, title: str, console=None) -> None:
    from rich.table import Table
    console = console or _console()
    table = Table(title=title, show_lines=True)
    for col in ("controller", "certificate", "V", "Vdot (derived)", "identity", "condition", "scenario value", "met"):
        table.add_column(col, overflow="fold")
    for c in checks:
        first = True
        rows = c.conditions or (None,)
        for cond in rows:
            head = [c.label if c.label != "controller" else c.controller,
                    (c.certificate or "none") + ("" if not first else f"\n{c.title}"), c.V, c.Vdot,
                    _yes(c.holds) if c.available else "-"] if first else ["", "", "", "", ""]
            if cond is None:
                tail = ["", "; ".join(c.notes), "no" if not c.ok else "yes"]
            else:
                label = cond.text if cond.source != "holds_when" else f"(residual vanishes if) {cond.text}"
                tail = [label, cond.value, {True: "yes", False: "NO", None: "assumed"}[cond.met]]
            _row(table, *head, *tail)
            first = False
    console.print(table)
    for c in checks:
        for note in c.notes:
            console.print(f"note: {c.label}: {note}")
    bad = [c for c in checks if not c.ok]
    for c in bad:
        for f in c.failures:
            console.print(f"not certified: {c.label if c.label != 'controller' else c.controller}: "
                          f"{c.certificate or c.controller}: {f}")
    console.print("certified" if not bad else "NOT certified")


def render_all(doc: dict, console=None) -> bool:
    """Every certificate with its symbolic verdict; True when each 'certificate' is accepted and
    each 'broken' variant refused."""
    from rich.table import Table
    console = console or _console()
    from rrarm.stability.certificates import certificates_path
    table = Table(title=f"stability certificates ({certificates_path()})", show_lines=True)
    for col in ("certificate", "kind", "paper", "V", "Vdot (derived)", "identity", "conditions", "verdict"):
        table.add_column(col, overflow="fold")
    good = True
    for name in doc["order"]:
        rec = doc["certificates"][name]
        conds = [_short(r) + ("" if r["symbolic"] == "open" else f" ({r['symbolic']})") for r in rec["conditions"]]
        if not rec["holds"]:
            conds = [f"residual: {rec['residual']}"] + [f"vanishes if {_short(r)}" for r in rec["holds_when"]] + conds
        verdict = "accepted" if rec["accepted"] else "refused"
        if rec["kind"] == "broken":
            verdict += " (as it must)" if not rec["accepted"] else " (BROKEN VARIANT ACCEPTED)"
        if not rec["accepted"]:
            verdict += ": " + "; ".join(rec["refused_by"])
        elif rec["holds_when"]:
            verdict += " only if " + ", ".join(_short(r) for r in rec["holds_when"])
        if (rec["kind"] == "certificate" and not rec["accepted"]) or (rec["kind"] == "broken" and rec["accepted"]):
            good = False
        _row(table, name, rec["kind"], rec["paper"], rec["V"], rec["Vdot"],
                      f"{_yes(rec['holds'])}" + ("" if rec["holds_explicit"] is None
                                                 else f" (explicit: {_yes(rec['holds_explicit'])})"),
                      "\n".join(conds), verdict)
    console.print(table)
    console.print("all certificates hold and every broken variant is refused" if good else
                  "UNEXPECTED: a certificate is refused or a broken variant accepted")
    return good


def _short(rec: dict) -> str:
    """A condition record in a few characters: 'K_D + D > 0', 'Gamma = Gamma^T > 0', ..."""
    x, req = _subject(rec), rec["requirement"]
    table = {"positive definite": f"{x} > 0", "symmetric positive definite": f"{x} = {x}^T > 0",
             "positive semidefinite": f"{x} >= 0", "> 0": f"{x} > 0", "zero": f"{x} = 0",
             "equal": f"{x} = plant's", "min eigenvalue >": f"min eig {x} > {rec.get('bound', 'bound')}"}
    return table.get(req, f"{x} {req}")


def _subject(rec: dict) -> str:
    return next(rec[k] for k in ("matrix", "gain", "model", "trajectory") if k in rec)


def main(argv=None) -> int:
    from rrfiles.interrupts import run_interruptibly
    from rrarm.cli.streams import one_line_warnings, silence_stdout

    def body() -> int:
        with one_line_warnings():
            try:
                return _main(argv)
            except BrokenPipeError:              # `rrarm-verify | head`: the reader has what it wanted
                silence_stdout()
                return EXIT_OK

    def interrupted(name: str, code: int) -> int:
        print(f"rrarm-verify: interrupted ({name})", file=sys.stderr)
        return code
    return run_interruptibly(body, interrupted)


def _main(argv) -> int:
    from rrarm.stability.certificates import CertificatesUnavailable, load_certificates
    from rrarm.stability.verify import verify_scenario
    ap = argparse.ArgumentParser(prog="rrarm-verify", description="Stability certificates of a scenario "
                                 "(or, without a file, all certificates).")
    ap.add_argument("scenario", nargs="?", type=Path, help="scenario YAML file")
    args = ap.parse_args(argv)
    from rrarm.model.generated import GeneratedCodeError
    from rrarm.model.physical import PhysicalParameterError
    from rrarm.scenario.schema import ScenarioError, load_scenario
    try:
        doc = load_certificates()
        if args.scenario is None:
            return EXIT_OK if render_all(doc) else EXIT_NOT_CERTIFIED
        scenario = load_scenario(args.scenario)
        checks = verify_scenario(scenario)
    except (ScenarioError, CertificatesUnavailable) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (GeneratedCodeError, PhysicalParameterError) as exc:
        # A robot folder that fails its checks, or parameters no rigid body has: bad input, never "certified".
        print(f"error: {args.scenario}: {str(exc).splitlines()[0]}", file=sys.stderr)
        return EXIT_BAD_INPUT
    render_scenario(checks, f"stability certificates: {args.scenario} ({scenario.name})")
    return EXIT_OK if all(c.ok for c in checks) else EXIT_NOT_CERTIFIED


if __name__ == "__main__":
    raise SystemExit(main())

"""python -m derive.certificates [--out DIR]: compute every certificate and write DIR/certificates.json
(default: generated/).  Prints the verdicts; exit 1 when a certificate the project relies on
(kind "certificate") is refused or a deliberately broken variant is accepted."""
from __future__ import annotations

import argparse
import hashlib
import json
import time
from pathlib import Path

from .build import all_certificates
from .emit import FILENAME, write_certificates

ROOT = Path(__file__).resolve().parents[2]


def _keep_manifest_consistent(out: Path, path: Path) -> None:
    """If generated/manifest.json already lists certificates.json (a `python -m derive` ran after
    the file existed), update that one entry so the runtime's hash check of generated/ stays
    green.  Not needed once `python -m derive` writes the certificates itself."""
    manifest = out / "manifest.json"
    if not manifest.is_file():
        return
    data = json.loads(manifest.read_text())
    files = data.get("files", {})
    if FILENAME in files:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
        if files[FILENAME] != digest:
            files[FILENAME] = digest
            manifest.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m derive.certificates", description=__doc__)
    ap.add_argument("--out", type=Path, default=ROOT / "generated" / "rr", help="output folder (default: generated/rr/)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    certs = all_certificates()
    path = write_certificates(args.out, certs)
    _keep_manifest_consistent(args.out, path)
    bad = []
    for c in certs:
        verdict = "accepted" if c.accepted else "refused"
        print(f"{c.name:42s} {c.kind:12s} {verdict:9s} Vdot = {c.Vdot}")
        if (c.kind == "certificate" and not c.accepted) or (c.kind == "broken" and c.accepted):
            bad.append(c.name)
    print(f"{len(certs)} certificates -> {path} in {time.perf_counter() - t0:.2f} s")
    if bad:
        print(f"error: unexpected verdicts: {', '.join(bad)}")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

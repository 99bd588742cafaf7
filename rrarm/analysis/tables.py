"""Tables of metrics: markdown/plain text (format_table) and rich (rich_table), and the rows of a
compare() result."""
from __future__ import annotations


def comparison_rows(cmp: dict) -> list[dict]:
    """One row per run of a compare() result, for format_table."""
    rows = []
    s = cmp["switches"]
    for name, per in cmp["controllers"].items():
        a, b = per.get("switch_1") or {}, per.get("switch_2") or {}
        row = {"controller": name, f"peak |e| {s[0]:g}s": a.get("peak_abs_e"),
               f"settling {s[0]:g}s": a.get("settling_time"), f"converge {s[0]:g}s": a.get("convergence_time"),
               f"decay {s[0]:g}s": a.get("decay_time"), f"overshoot % {s[0]:g}s": a.get("overshoot_pct")}
        if len(s) > 1:
            row.update({f"peak |e| {s[1]:g}s": b.get("peak_abs_e"), f"overshoot % {s[1]:g}s": b.get("overshoot_pct")})
        rows.append(row)
    return rows


def _cell(v, floatfmt: str) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return format(v, floatfmt)
    if isinstance(v, (list, tuple)):
        return ", ".join(_cell(x, floatfmt) for x in v)
    return str(v).replace("|", "\\|")


def format_table(rows: list[dict], columns: list[str] | None = None, floatfmt: str = ".4g") -> str:
    """A markdown table (readable as plain text) of a list of dicts; columns default to the keys
    in first-seen order; None prints as n/a, booleans as yes/no."""
    if columns is None:
        columns = list(dict.fromkeys(k for r in rows for k in r))
    cells = [[_cell(r.get(c), floatfmt) for c in columns] for r in rows]
    head = [c.replace("|", "\\|") for c in columns]
    width = [max(len(h), *(len(row[i]) for row in cells)) if cells else len(h) for i, h in enumerate(head)]

    def line(values):
        return "| " + " | ".join(v.ljust(w) for v, w in zip(values, width)) + " |"
    return "\n".join([line(head), "|" + "|".join("-" * (w + 2) for w in width) + "|", *map(line, cells)])


def rich_table(rows: list[dict], columns: list[str] | None = None, title: str | None = None,
               floatfmt: str = ".4g"):
    """The same table as a rich.table.Table, for rich.print."""
    from rich.table import Table
    if columns is None:
        columns = list(dict.fromkeys(k for r in rows for k in r))
    table = Table(title=title)
    for c in columns:
        table.add_column(c)
    for r in rows:
        table.add_row(*(_cell(r.get(c), floatfmt).replace("\\|", "|") for c in columns))
    return table

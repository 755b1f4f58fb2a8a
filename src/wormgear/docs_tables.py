"""Variable tables of the FMUs, from their declarations (fmu/models) or a built FMU.

`wormgear info` prints them; docs/fmu-variables.md is `variables_page()` (regenerate it
with `python -m wormgear.docs_tables > docs/fmu-variables.md`) and a test keeps the two
equal, so the documentation cannot drift from the interface.
"""
from __future__ import annotations

import re
from pathlib import Path

from . import fmubuild
from .errors import UserError


def _fmt_start(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _collapse(rows: list[dict]) -> list[dict]:
    """T_table[1..8] -> one row T_table[1..8] with the start values listed."""
    out, i = [], 0
    while i < len(rows):
        r = rows[i]
        m = re.fullmatch(r"(.+)\[1\]", r["name"])
        if m:
            base, j, starts = m.group(1), i, []
            while j < len(rows) and re.fullmatch(re.escape(base) + r"\[\d+\]", rows[j]["name"]):
                starts.append(rows[j]["start"])
                j += 1
            out.append({**r, "name": f"{base}[1..{j - i}]",
                        "start": ", ".join(starts) if len(set(starts)) > 1 else starts[0]})
            i = j
            continue
        out.append(r)
        i += 1
    return out


def variable_rows(model: str) -> list[dict]:
    """Rows (name, causality, type, unit, start, description) of parameters, inputs and
    outputs; from fmu/models/<model> or, for a path, from the FMU's model description."""
    if model.lower().endswith(".fmu"):
        from fmpy import read_model_description
        path = Path(model)
        if not path.exists():
            raise UserError(f"{path}: no such file (give the path of an .fmu, or a model name: "
                            f"{', '.join(fmubuild.MODEL_NAMES)})")
        md = read_model_description(str(path), validate=False)
        enum_items = {t.name: [it.name for it in t.items] for t in md.typeDefinitions
                      if getattr(t, "items", None)}
        rows = []
        for v in md.modelVariables:
            if v.causality not in ("parameter", "input", "output"):
                continue
            vtype = v.declaredType.name if v.type == "Enumeration" else v.type
            start = v.start
            if start is not None and v.type == "Real":
                start = float(start)
            elif start is not None and v.type == "Integer":
                start = int(start)
            if v.type == "Enumeration" and start is not None:
                start = f"{int(start)} ({enum_items[v.declaredType.name][int(start) - 1]})"
            rows.append(dict(name=v.name, causality=v.causality, type=vtype.rsplit(".", 1)[-1],
                             unit=v.unit or "", start=_fmt_start(start),
                             description=v.description or ""))
        return _collapse(rows)
    if model not in fmubuild.MODEL_NAMES:
        import difflib
        hint = difflib.get_close_matches(model, fmubuild.MODEL_NAMES, n=1)
        raise UserError(f"unknown model '{model}'" + (f": did you mean '{hint[0]}'?" if hint else "")
                        + f" Choose {', '.join(fmubuild.MODEL_NAMES)} or give an .fmu file.")
    d = fmubuild.load_declaration(model)
    rows = []
    for s in d.scalars:
        if s.causality not in ("parameter", "input", "output"):
            continue
        if s.base_type == "Enumeration":
            items = d.enumerations[s.declared_type].items
            start = f"{s.start} ({items[int(s.start) - 1][0]})"
            vtype = d.enumerations[s.declared_type].short
        else:
            start, vtype = _fmt_start(s.start), s.base_type
        rows.append(dict(name=s.name, causality=s.causality, type=vtype, unit=s.unit or "",
                         start=start, description=s.description))
    return _collapse(rows)


def markdown_table(rows: list[dict]) -> str:
    lines = ["| name | causality | type | unit | default | meaning |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        desc = r["description"].replace("|", "\\|")
        lines.append(f"| `{r['name']}` | {r['causality']} | {r['type']} | {r['unit']} | "
                     f"{r['start']} | {desc} |")
    return "\n".join(lines)


INTRO = """\
# FMU variables

Every parameter, input and output of the three WormGear FMUs: name, causality, type, unit
(SI; empty: dimensionless), default, meaning. Parameters have variability `fixed`: set them
before initialization (in fmpy: `start_values`). Enumerations are FMI enumerations; set them
by number (the default's item is given in brackets; every value is in the table of
enumerations below). The `[1..8]` arrays are eight scalar variables
`T_table[1]` ... `T_table[8]`, of which the first `nTable` are used.

This page is generated from the FMU declarations in `fmu/models/` by
`python -m wormgear.docs_tables > docs/fmu-variables.md`; a test checks that it is current.
`wormgear info NAME` prints the same table in the terminal.
"""


def enumerations_table() -> str:
    """Every enumeration parameter of the FMUs with all its values."""
    models, items = {}, {}     # parameter name -> FMUs using it, its (literal, meaning) list
    for name in fmubuild.MODEL_NAMES:
        d = fmubuild.load_declaration(name)
        for s in d.scalars:
            if s.base_type == "Enumeration" and s.causality == "parameter":
                models.setdefault(s.name, []).append(name)
                items[s.name] = d.enumerations[s.declared_type].items
    lines = ["| parameter | FMU | value | item | meaning |", "|---|---|---|---|---|"]
    for parameter, used_by in models.items():
        for value, (literal, meaning) in enumerate(items[parameter], start=1):
            meaning = meaning.replace("|", "\\|")
            lines.append(f"| `{parameter}` | {', '.join(used_by)} | {value} | {literal} | {meaning} |")
    return "\n".join(lines)


def variables_page() -> str:
    parts = [INTRO]
    for name in fmubuild.MODEL_NAMES:
        d = fmubuild.load_declaration(name)
        parts.append(f"## {name}\n\n{d.description}.\n\n{markdown_table(variable_rows(name))}\n")
    parts.append("## Enumerations\n\nSet an enumeration parameter by its value (an integer; "
                 "in `wormgear` and scenario files also by its item name).\n\n"
                 f"{enumerations_table()}\n")
    return "\n".join(parts)


if __name__ == "__main__":
    print(variables_page(), end="")

#!/usr/bin/env python3
"""The FMI misuse probes of tests/test_fmi_layer.py against the FMUs OpenModelica exports.

Exports WormGear.FMU.* with omc (or takes --fmu-dir), runs the probes on them (each probe in
its own process, as the suite does for FMUs of other tools) and prints one row per probe:
how each FMU answered (passed, failed with the first line of why, crashed, hung, or skipped
where the FMU does not offer the feature).

Usage: python scripts/probe_openmodelica.py [--fmu-dir DIR]
"""
from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
from wormgear import fmubuild  # noqa: E402


def outcome(case: ET.Element) -> str:
    for kind in ("failure", "error"):
        node = case.find(kind)
        if node is not None:
            text = (node.text or "") + "\n" + (node.get("message") or "")
            if "crashed" in text:
                return "crashed"
            if "hung" in text:
                return "hung"
            lines = [ln.strip()[1:].strip() for ln in text.splitlines() if ln.strip().startswith("E ")]
            why = lines[0] if lines else text.strip().splitlines()[0]
            return "failed: " + why.replace("|", "/")[:70]
    node = case.find("skipped")
    if node is not None:
        why = node.get("message") or ""
        return "n/a: " + ("no FMU state declared" if "FMU state" in why else
                          "checks our own wording" if "wording" in why else why[:50])
    return "passed"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fmu-dir", type=Path, default=None,
                        help="folder with the three OpenModelica FMUs (default: export them)")
    args = parser.parse_args(argv)
    fmu_dir = args.fmu_dir
    if fmu_dir is None:
        fmu_dir = Path(tempfile.mkdtemp(prefix="wormgear-om-"))
        fmubuild.build_with_openmodelica(fmu_dir)
    report = Path(tempfile.mkdtemp(prefix="wormgear-probes-")) / "probes.xml"
    subprocess.run([sys.executable, "-m", "pytest", "tests/test_fmi_layer.py", "-q",
                    "-p", "no:cacheprovider", "--fmu-dir", str(fmu_dir), f"--junitxml={report}"],
                   cwd=ROOT, capture_output=True, text=True)
    rows = defaultdict(dict)
    for case in ET.parse(report).getroot().iter("testcase"):
        found = re.match(r"(test_\w+)\[(\w+)\]", case.get("name", ""))
        if found and found.group(2) in fmubuild.MODEL_NAMES:
            rows[found.group(1)][found.group(2)] = outcome(case)
    totals = defaultdict(int)
    print("| probe | " + " | ".join(fmubuild.MODEL_NAMES) + " |")
    print("|---|" + "---|" * len(fmubuild.MODEL_NAMES))
    for probe, by_model in rows.items():
        cells = [by_model.get(m, "-") for m in fmubuild.MODEL_NAMES]
        for c in cells:
            totals[c.split(":")[0].replace("n/a", "not applicable")] += 1
        print(f"| {probe.removeprefix('test_').replace('_', ' ')} | " + " | ".join(cells) + " |")
    print()
    print(", ".join(f"{n} {k}" for k, n in sorted(totals.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())

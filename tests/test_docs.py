"""The documentation is executed, not just read: its Python blocks run against freshly
built FMUs, its Modelica example compiles and obeys the law it states, every `wormgear`
command it shows parses, every class and file it names exists, and the variable tables
equal the FMU declarations."""
from __future__ import annotations

import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from wormgear import cli, docs_tables, fmubuild, modelica, scenarios

import docs_models

REPO = fmubuild.REPO
DOCS = sorted((REPO / "docs").glob("*.md"))
PAGES = DOCS + [REPO / "README.md"]
FENCE = re.compile(r"^```([\w-]*)[^\n]*\n(.*?)^```", re.S | re.M)


def blocks(page: Path, lang: str) -> list[str]:
    return [body for kind, body in FENCE.findall(page.read_text()) if kind == lang]


PY_PAGES = [p for p in PAGES if blocks(p, "python")]


@pytest.mark.parametrize("page", PY_PAGES, ids=[p.name for p in PY_PAGES])
def test_python_blocks_run(page, native_fmu_dir, tmp_path, monkeypatch, capfd):
    """The blocks of a page run in order in one namespace, from a folder laid out like the
    repository (fmu/build/fmus holds the FMUs under test), and print no warning."""
    (tmp_path / "fmu" / "build").mkdir(parents=True)
    (tmp_path / "fmu" / "build" / "fmus").symlink_to(native_fmu_dir, target_is_directory=True)
    for name in ("scenarios", "WormGear.mo", "Resources"):
        if (REPO / name).exists():
            (tmp_path / name).symlink_to(REPO / name)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    namespace = {"__name__": "__doc__"}
    for i, code in enumerate(blocks(page, "python"), start=1):
        exec(compile(code, f"{page.name} python block {i}", "exec"), namespace)
    out, err = capfd.readouterr()
    assert "warning" not in (out + err).lower(), out + err


RUMOCA_DOCS_MODELS = {n: src for n, src in docs_models.models().items()
                      if docs_models.with_wormgear_parts(src)}


def test_the_docs_show_every_heat_port_hookup():
    assert set(docs_models.models()) == {"WormHoist", "GearAtFixedTemperature",
                                          "GearCooledByConvection", "GearWithItsOwnMass"}
    assert "GearCooledByConvection" not in RUMOCA_DOCS_MODELS     # MSL Convection: omc only


@pytest.mark.parametrize("name", sorted(RUMOCA_DOCS_MODELS))
def test_modelica_example_of_the_docs_simulates_and_obeys_its_law(name):
    """The MSL examples, with the MSL classes swapped for WormGear's plug-compatible
    ones (rumoca has no MSL), compile, simulate, and do what the page says."""
    src = docs_models.with_wormgear_parts(RUMOCA_DOCS_MODELS[name])
    r = modelica.simulate(modelica.load_source(src, name), docs_models.experiment(src))
    docs_models.check(name, r)


def test_class_names_in_the_docs_exist():
    known = {c.name for c in modelica.list_classes()}
    for page in PAGES:
        text = page.read_text()
        for name in set(re.findall(r"\bWormGear(?:\.[A-Z]\w*)+", text)):
            if name.endswith(".mo"):
                continue
            # WormGear.Examples.* style wildcards and enumeration literals
            parts = name.split(".")
            assert name in known or ".".join(parts[:-1]) in known, f"{page.name}: {name}"
    for example in ("WormDrivesSun", "SunBackDrivesWorm", "SelfLockingCreep", "LeftHandThread",
                    "ViscousLossesOnly", "ThermalWarmUp", "TorsenBiasRatio", "PowerFlowRegimes"):
        if example in (REPO / "docs" / "modelica-tools.md").read_text():
            assert f"WormGear.Examples.{example}" in known, example


def test_variables_page_is_current():
    page = (REPO / "docs" / "fmu-variables.md").read_text()
    assert page == docs_tables.variables_page(), (
        "docs/fmu-variables.md is stale: python -m wormgear.docs_tables > docs/fmu-variables.md")


def _command_lines():
    out = []
    for page in PAGES:
        for body in blocks(page, "sh"):
            for line in body.splitlines():
                line = line.split("  #")[0].strip()
                if line.startswith("wormgear "):
                    out.append((page.name, line))
    for text in (cli.MAIN_HELP, cli.BUILD_HELP, cli.SIMULATE_HELP, cli.MAP_HELP, cli.SWEEP_HELP,
                 cli.INFO_HELP):
        for line in text.splitlines():
            line = line.split("  #")[0].strip()
            if line.startswith("wormgear "):
                out.append(("--help", line))
    return out


COMMANDS = _command_lines()


@pytest.mark.parametrize("where,line", COMMANDS, ids=[f"{w}: {l[:60]}" for w, l in COMMANDS])
def test_every_documented_command_parses(where, line):
    argv = shlex.split(line)[1:]
    args = cli.build_parser().parse_args(argv)
    named = {s.name for s in scenarios.list_scenarios()}
    if args.command in ("simulate", "sweep") and getattr(args, "scenario", None):
        assert args.scenario in named or args.scenario.endswith((".toml", ".json")), line
    if args.command == "sweep" and not (args.grid or args.random):
        assert scenarios.load_scenario(args.scenario).sweep, f"{line}: the scenario has no [sweep]"


@pytest.mark.parametrize("where,line", COMMANDS, ids=[f"{w}: {l[:60]}" for w, l in COMMANDS])
def test_every_parameter_a_documented_command_sets_is_in_effect(where, line, native_fmu_dir):
    """An example that sets a parameter the run ignores teaches the wrong thing."""
    args = cli.build_parser().parse_args(shlex.split(line)[1:])
    if args.command not in ("simulate", "sweep") or not getattr(args, "scenario", None) \
            or not args.scenario in {s.name for s in scenarios.list_scenarios()}:
        return
    s = scenarios.load_scenario(args.scenario)
    named = [p.split("=")[0] for p in (args.set or [])]
    if args.command == "sweep":
        named += [a.split("=")[0] for a in (args.grid or []) + (args.random or [])]
        if not (args.grid or args.random) and s.sweep:
            named += [n for table in s.sweep.values() if isinstance(table, dict) for n in table]
    model = scenarios.FmuModel.open(scenarios.resolve_fmu(s.fmu, native_fmu_dir))
    params = {**s.parameters, **scenarios.split_overrides(
        model, cli._overrides([p for p in (args.set or [])]))[0]}
    idle = scenarios.parameters_not_in_effect(model, model.start_values(params))
    assert not [n for n in named if scenarios.base_name(n) in idle], (line, idle)


def test_every_scenario_is_documented():
    text = (REPO / "docs" / "cli.md").read_text()
    for s in scenarios.list_scenarios():
        assert f"`{s.name}`" in text, s.name


def test_links_and_images_resolve():
    for page in PAGES:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
            if "://" in target:
                continue
            assert (page.parent / target).exists(), f"{page.name}: {target}"


SOURCE_GLOBS = ("*.md", "*.mo", "*.toml", "Makefile", "src/**/*.py", "scripts/*", "tests/*.py",
                "fmu/**/*.[ch]", "fmu/**/*.toml", "docs/*.md", "scenarios/*", ".ci/*", "examples/*")
DOCS_PATH = re.compile(r"(?<![\w/.])docs/([\w.-]+(?:/[\w.-]+)*)")


def test_every_docs_path_named_in_sources_and_docs_exists():
    """A comment, docstring or page that sends the reader to docs/... names a file there."""
    files = {f for pattern in SOURCE_GLOBS for f in REPO.glob(pattern) if f.is_file()
             and not f.relative_to(REPO).parts[:2] == ("fmu", "build")}   # build output
    named = 0
    for f in sorted(files):
        for target in DOCS_PATH.findall(f.read_text(errors="replace")):
            target = target.rstrip(".")
            named += 1
            assert (REPO / "docs" / target).exists(), f"{f.relative_to(REPO)}: docs/{target}"
    assert named > 20, "the scan found almost no docs/ path: is the pattern broken?"


def test_shipped_images_are_what_the_script_draws_today(native_fmu_dir, tmp_path):
    """scripts/make_doc_images.py redraws every image of the docs and of WormGear.mo from
    today's code and FMUs; the shipped PNGs must match it pixel for pixel (matplotlib is
    pinned, so a difference means a stale image: run the script)."""
    import importlib.util
    from matplotlib.image import imread
    spec = importlib.util.spec_from_file_location("make_doc_images",
                                                  REPO / "scripts" / "make_doc_images.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    drawings, runs = tmp_path / "drawings", tmp_path / "runs"
    assert script.main(["--out", str(drawings), "--docs-out", str(runs),
                        "--fmu-dir", str(native_fmu_dir)]) == 0
    pairs = [(drawings / p.name, p) for p in (REPO / "Resources" / "Images").glob("*.png")]
    pairs += [(runs / p.name, p) for p in (REPO / "docs" / "img").glob("*.png")]
    assert len(pairs) >= 7
    for fresh, shipped in pairs:
        assert fresh.exists(), f"{shipped.name} is not drawn by scripts/make_doc_images.py"
        a, b = imread(fresh), imread(shipped)
        assert a.shape == b.shape, f"{shipped}: stale (size), run scripts/make_doc_images.py"
        differing = np.mean(np.any(np.abs(a - b) > 1 / 255, axis=-1))
        assert differing < 1e-4, f"{shipped}: stale ({differing:.2%} of the pixels differ)"


def test_no_page_has_a_stray_line_in_its_prose():
    """A line of one character outside code blocks is a leftover (README once had an 'X'
    in the middle of a sentence)."""
    stray = []
    for page in PAGES:
        fenced = False
        for n, line in enumerate(page.read_text().splitlines(), start=1):
            if line.startswith("```"):
                fenced = not fenced
            elif not fenced and len(line.strip()) == 1 and line.strip() not in "|-*":
                stray.append(f"{page.name}:{n}: {line!r}")
    assert stray == []

"""`--help` of every command: usage line `python -m <module>`, help text for every option, the unit
of every option that has one, its default, and the same names and units for the same things
(scenarios/common/cli.py). The help texts are the real output of `python -m <module> --help`."""
import argparse
import importlib
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

COMMANDS = ["scenarios.nominal", "scenarios.sweep", "scenarios.contact_patches", "scenarios.modes", "scenarios.rigs",
            "scenarios.defects", "scenarios.lenoir", "scenarios.render", "scenarios.view",
            "validation.crosscheck", "validation.paper.calibrate", "validation.paper.paper_comparison",
            "benchmarks.bench_model", "benchmarks.bench_fastsim", "benchmarks.bench_sweep",
            "benchmarks.bench_paper_solver", "validation.paper.solver_artifact",
            "validation.paper.physical_mechanisms", "scenarios.faults", "scenarios.profiles",
            "benchmarks.bench_bearing", "benchmarks.bench_bearing_model", "scenarios.dataset",
            "scenarios.diagnosis", "benchmarks.bench_dataset", "benchmarks.bench_profiles", "scenarios.stability",
            "scenarios.identify", "validation.fleet", "validation.bearing_housing",
            "validation.spall_size", "validation.library_loo", "validation.updating_loo",
            "benchmarks.bench_compile"]

COMMON_UNITS = {"--speed": "[km/h]", "--load": "[t]", "--duration": "[s]"}


@pytest.fixture(scope="module")
def helps():
    """module -> (returncode, stdout, stderr) of `python -m module --help`, run in parallel."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg", "COLUMNS": "100"}
    procs = {m: subprocess.Popen([sys.executable, "-m", m, "--help"], cwd=ROOT, env=env,
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for m in COMMANDS}
    return {m: (p.wait(timeout=120), p.stdout.read(), p.stderr.read()) for m, p in procs.items()}


def _option_blocks(text):
    """Option string (or positional name) -> its help block: the invocation line and the
    indented lines after it."""
    blocks, current = {}, []
    for line in text.splitlines():
        if re.match(r"^  \S", line):
            invocation = line[2:].split("  ")[0]
            current = re.findall(r"(?<![\w-])--?[\w-]+", invocation) or [invocation.split()[0]]
            for n in current:
                blocks[n] = line
        elif current and line.startswith(" " * 10):
            for n in current:
                blocks[n] += " " + line.strip()
        else:
            current = []
    return {k: " ".join(v.split()) for k, v in blocks.items()}


def _parser(module):
    return importlib.import_module(module).build_parser()


@pytest.mark.parametrize("module", COMMANDS)
def test_usage_line_and_description(helps, module):
    code, out, err = helps[module]
    assert code == 0, err
    assert out.startswith(f"usage: python -m {module}"), out[:200]
    assert "Traceback" not in err
    assert not re.search(r"issue\s*#?\d", out, re.I), "help text cites an issue number"
    ap = _parser(module)
    assert ap.description and ap.description.splitlines()[0].strip() in out


@pytest.mark.parametrize("module", COMMANDS)
def test_every_option_has_help_unit_and_default(helps, module):
    from scenarios.common import cli
    out = helps[module][1]
    blocks = _option_blocks(out)
    ap = _parser(module)
    for action in ap._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        name = action.option_strings[0] if action.option_strings else action.metavar
        assert action.help and action.help != argparse.SUPPRESS, f"{name}: no help text"
        block = blocks.get(name)
        assert block, f"{name} missing from --help:\n{out}"
        assert len(block) > len(name) + 15, f"{name}: help too short: {block!r}"
        if isinstance(action.type, (cli.Number, cli.Values)) and action.type.unit != "-":
            assert f"[{action.type.unit}]" in block, f"{name}: no unit in {block!r}"
        if action.option_strings:
            assert "default" in block.lower(), f"{name}: no default in {block!r}"
            if action.default not in (None, False) and isinstance(action.default, (int, float)):
                shown = f"{action.default:g}"
                assert shown in block, f"{name}: default {shown} not shown in {block!r}"
        if name in COMMON_UNITS:
            assert COMMON_UNITS[name] in block, f"{name}: expected unit {COMMON_UNITS[name]}"


@pytest.mark.parametrize("module", COMMANDS)
def test_common_names_and_output_layout(module):
    """--out defaults to results/<command> (render/view: inside the run folder); the common
    quantities have the same type (unit and range) everywhere."""
    from scenarios.common import cli
    ap = _parser(module)
    acts = {a.option_strings[0]: a for a in ap._actions if a.option_strings}
    # render writes into the run folder; bench_dataset's default is a temporary folder (a
    # benchmark leaves no 30 MB dataset behind unless asked)
    if "--out" in acts and module not in ("scenarios.render", "benchmarks.bench_dataset"):
        assert acts["--out"].default == f"results/{module.rsplit('.', 1)[-1]}"
    for opt, typ in (("--speed", cli.SPEED), ("--load", cli.LOAD)):
        if opt in acts:
            assert acts[opt].type is typ, f"{module} {opt}"
    if "--params" in acts:
        assert isinstance(acts["--params"].type, cli.ParamsFile)
    if "--rig" in acts:
        assert tuple(acts["--rig"].choices) == cli.RIGS


def test_rigs_match_the_model():
    """scenarios.common.cli.RIGS (kept free of Exudyn imports) is the model's list."""
    from model.bogie import RIGS
    from scenarios.common import cli
    assert cli.RIGS == RIGS


def test_starts_match_the_model():
    """scenarios.common.cli.STARTS is the model's list of initial states."""
    from model.solver import STARTS
    from scenarios.common import cli
    assert cli.STARTS == STARTS

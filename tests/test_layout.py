"""The tree shows the data flow: every import points down, and what the controllers may know
never imports the truth.

`pa10_drake/control/` and `pa10_drake/model/` hold what a real controller has (its laws, the
identified model, the friction estimate); `pa10_drake/truth/` holds what it may not see.
A controller importing the truth would let simulated knowledge leak into the control law.

Above them the packages stand on floors (`FLOORS`, also docs/architecture.md): a module may
import its own package and the floors below its own, never a sibling on its floor or anything
above it — lazy imports inside functions included. So the `Scenario` sits above every config
it aggregates and below everything that builds or runs one.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "pa10_drake"
SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"

# The floors, bottom up: (package or module prefix, what it is for). A prefix names the
# longest match: `hardware.lcm_config` (the scenario's `hardware:` section, a config) stands
# below the `Scenario` that aggregates it, the rest of `hardware` above the simulation.
FLOORS = (
    (("common",), "shared by all, no physics"),
    (("truth", "model", "references"),
     "what the controllers may not see · what they may know · what they follow"),
    (("control",), "the control laws and their systems"),
    (("baselines", "viewing", "hardware.lcm_config"),
     "the paper's baseline device · Meshcat scene and operator · the LCM boundary's config"),
    (("scenario",), "the typed Scenario: every section of a run, loaded and checked"),
    (("simulation",), "one run: diagram, simulate, stop, judge, write"),
    (("hardware", "benchmarks"), "a run split over LCM · the speed measurements"),
    (("paper", "sweeps"), "the paper's study · parameter sweeps on Dask"),
    (("identification", "tuning"), "identifying friction and stiffness · choosing gains"),
)
FLOOR = {f"pa10_drake.{name}": level for level, (names, _) in enumerate(FLOORS)
         for name in names}


def _Imports(path: Path) -> dict[str, int]:
    """Every module `path` imports (at the top or inside a function) → its first line."""
    tree = ast.parse(path.read_text())
    out = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names = [node.module]
            if node.module.startswith("pa10_drake"):  # `from pa10_drake.paper import claims`
                names += [f"{node.module}.{a.name}" for a in node.names]
            for name in names:
                out.setdefault(name, node.lineno)
        elif isinstance(node, ast.Import):
            for a in node.names:
                out.setdefault(a.name, node.lineno)
    return out


def _Module(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def Home(module: str) -> str | None:
    """The floor entry a module belongs to (the longest matching prefix), None outside."""
    best = None
    for prefix in FLOOR:
        if (module == prefix or module.startswith(prefix + ".")) and \
                (best is None or len(prefix) > len(best)):
            best = prefix
    return best


def UpwardImports(path: Path, module: str | None = None) -> list[str]:
    """`path`'s imports (as the module `module`, default its place in the package) of a
    sibling on its floor or of a floor above its own."""
    home = Home(module or _Module(path))
    bad, seen = [], set()
    for name, line in _Imports(path).items():
        target = Home(name)
        if home is None or target is None or target == home or (target, line) in seen:
            continue
        if FLOOR[target] >= FLOOR[home]:
            seen.add((target, line))
            bad.append(f"{name} (line {line}: floor {FLOOR[target]} from {FLOOR[home]})")
    return bad


MODULES = sorted(p for p in PACKAGE.rglob("*.py") if "pa10_lcmtypes" not in p.parts)


def test_every_package_stands_on_a_floor():
    homeless = [_Module(p) for p in MODULES if _Module(p) != "pa10_drake" and
                Home(_Module(p)) is None]
    assert not homeless, f"not on any floor of FLOORS: {homeless}"


def test_the_root_package_imports_nothing():
    assert not [m for m in _Imports(PACKAGE / "__init__.py") if m.startswith("pa10_drake")]


@pytest.mark.parametrize("path", MODULES, ids=_Module)
def test_every_import_points_down(path):
    bad = UpwardImports(path)
    assert not bad, f"{_Module(path)} imports upward: {bad}"


def test_the_floor_check_sees_lazy_and_package_imports(tmp_path):
    probe = tmp_path / "probe.py"
    # The scenario importing the simulation inside a function: upward.
    probe.write_text("def F():\n    from pa10_drake.simulation import runner\n")
    bad = UpwardImports(probe, "pa10_drake.scenario.probe")
    assert bad and all("line 2: floor 5 from 4" in b for b in bad), bad
    # ... importing a module of a lower floor by its package: down.
    probe.write_text("from pa10_drake.model import identified_model\n")
    assert UpwardImports(probe, "pa10_drake.scenario.probe") == []
    # A sibling on the same floor (the model importing the truth): refused.
    probe.write_text("from pa10_drake import truth\nimport pa10_drake.truth.robot\n")
    assert len(UpwardImports(probe, "pa10_drake.model.probe")) == 2
    # The hardware's config stands below the scenario, the rest of the hardware above it.
    probe.write_text("from pa10_drake.hardware.lcm_config import HardwareConfig\n")
    assert UpwardImports(probe, "pa10_drake.scenario.probe") == []
    probe.write_text("from pa10_drake.hardware.cli import LoadScenarioArgs\n")
    assert UpwardImports(probe, "pa10_drake.scenario.probe")


def test_module_names_are_not_repeated():
    # One file per name across the package and the scripts, so that `run.py` or `report.py`
    # names one place (the scripts are entry points; the library module is named for its job).
    stems: dict[str, list[str]] = {}
    for p in [*MODULES, *sorted(SCRIPTS.glob("*.py"))]:
        if p.name != "__init__.py":
            stems.setdefault(p.stem, []).append(str(p.relative_to(PACKAGE.parent)))
    repeated = {s: where for s, where in stems.items() if len(where) > 1}
    assert not repeated, repeated


CONTROLLER_SIDE = sorted((PACKAGE / "control").glob("*.py")) + sorted(
    (PACKAGE / "model").glob("*.py"))


def test_the_controller_side_has_modules():
    names = {p.stem for p in CONTROLLER_SIDE}
    assert {"opspace", "osc_law", "multirate_law", "identified_model",
            "friction_estimate"} <= names


@pytest.mark.parametrize("path", CONTROLLER_SIDE, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_controller_side_never_imports_the_truth(path):
    bad = [m for m in _Imports(path) if m.startswith("pa10_drake.truth")]
    assert not bad, f"{path.relative_to(PACKAGE)} imports {bad}"


@pytest.mark.parametrize("path", sorted((PACKAGE / "truth").glob("*.py")),
                         ids=lambda p: p.stem)
def test_truth_never_imports_the_controllers(path):
    bad = [m for m in _Imports(path) if m.startswith(("pa10_drake.control", "pa10_drake.model"))]
    assert not bad, f"{path.relative_to(PACKAGE)} imports {bad}"


# The LCM boundary (pa10_drake/hardware): the controller's half builds no truth, and the
# driver's half runs no controller law; each sees the other only through the messages.
HARDWARE = PACKAGE / "hardware"
CONTROLLER_HALF = ("client", "controller_station", "messages", "lcm_config")
DRIVER_HALF = ("driver", "messages", "lcm_config")
# Everything that runs a controller law: the laws and every floor that builds a run.
CONTROLLER_PACKAGES = ("pa10_drake.control",) + tuple(
    p for p in FLOOR if FLOOR[p] >= FLOOR["pa10_drake.scenario"] and
    not p.startswith("pa10_drake.hardware"))


@pytest.mark.parametrize("stem", CONTROLLER_HALF)
def test_the_controller_half_of_the_boundary_never_imports_the_truth(stem):
    bad = [m for m in _Imports(HARDWARE / f"{stem}.py")
           if m.startswith(("pa10_drake.truth", "pa10_drake.hardware.sim_robot",
                            "pa10_drake.hardware.driver"))]
    assert not bad, f"hardware/{stem}.py imports {bad}"


@pytest.mark.parametrize("stem", DRIVER_HALF)
def test_the_driver_half_of_the_boundary_never_imports_the_controllers(stem):
    bad = [m for m in _Imports(HARDWARE / f"{stem}.py")
           if m.startswith(CONTROLLER_PACKAGES + ("pa10_drake.hardware.client",
                                                  "pa10_drake.hardware.controller_station"))]
    assert not bad, f"hardware/{stem}.py imports {bad}"

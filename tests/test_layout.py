"""The tree shows the data flow: every import points down, and what the controllers may know
never imports the truth.

`pa10_drake/control/` and `pa10_drake/model/` hold what a real controller has (its laws, the
identified model, the friction estimate); `pa10_drake/truth/` holds what it may not see.
A controller importing the truth would let simulated knowledge leak into the control law.

Above them the packages stand on floors (`pa10_drake/layout.py`'s `FLOORS`, generated into
docs/architecture.md): a module may
import its own package and the floors below its own, never a sibling on its floor or anything
above it — lazy imports inside functions included. So the `Scenario` sits above every config
it aggregates and below everything that builds or runs one.
"""


import pytest

from pa10_drake import layout
from pa10_drake.layout import FLOOR, ROOT_MODULES, Home, UpwardImports

PACKAGE = layout.PACKAGE
SCRIPTS = PACKAGE.parent / "scripts"
_Imports = layout.Imports
_Module = layout.Module


MODULES = layout.SourceFiles()


def test_every_package_stands_on_a_floor():
    homeless = [_Module(p) for p in MODULES if _Module(p) not in ROOT_MODULES and
                Home(_Module(p)) is None]
    assert not homeless, f"not on any floor of FLOORS: {homeless}"


@pytest.mark.parametrize("name", ROOT_MODULES)
def test_the_root_modules_import_nothing_of_the_package(name):
    path = PACKAGE / ("__init__.py" if name == "pa10_drake" else name.split(".")[-1] + ".py")
    assert not [m for m in _Imports(path) if m.startswith("pa10_drake")]


def test_the_architecture_doc_shows_the_current_tree_and_floors():
    # docs/architecture.md's generated blocks (`python -m pa10_drake.layout` rewrites them)
    text = layout.ARCHITECTURE.read_text(encoding="utf-8")
    assert layout.Regenerated(text) == text, "run: python -m pa10_drake.layout"


def test_the_generated_tree_names_every_module_and_floor():
    tree, floors = layout.Tree(), layout.FloorsTable()
    for path in MODULES:
        if path.name != "__init__.py":
            assert f" {path.name} " in f" {tree} ".replace("\n", " "), path
    for names, _ in layout.FLOORS:
        for name in names:
            assert f"`{name.replace('.', '/')}`" in floors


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

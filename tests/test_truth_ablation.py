"""The truth ablation's rows (pa10_drake/paper/ablation.py): from the rigid
fragment exactly, one change per row, to the default truth exactly."""

from pathlib import Path

from pa10_drake.paper import reproduction_report
from pa10_drake.paper.ablation import ROWS, RowOverrides, WithOnePeriodLatency
from pa10_drake.scenario.scenario import LoadScenario, ScenarioData
from pa10_drake.scenario.scenario_files import DumpYaml

REPO = Path(__file__).resolve().parent.parent
FIG4 = REPO / "diagrams" / "fig4_line.yaml"


def _Load(text="{}", name="multirate"):
    return LoadScenario(filename=FIG4, scenario_name=name, scenario_text=text)


def test_rows_go_from_the_rigid_fragment_to_the_default_truth():
    rows = RowOverrides()
    assert len(rows) == len(ROWS)
    rigid = _Load("{inherit: [diagrams/fragments/truth_rigid.yaml]}")
    first = _Load(DumpYaml(rows[0][1]))
    assert reproduction_report.TruthDifferences(ScenarioData(rigid), ScenarioData(first)) == []
    last = _Load(DumpYaml(rows[-1][1]))
    assert reproduction_report.TruthDifferences(ScenarioData(_Load()), ScenarioData(last)) == []
    assert last.robot.drive.elastic and not first.robot.drive.elastic
    # every row changes the truth (or the estimate)
    data = [ScenarioData(_Load(DumpYaml(o))) for _, o in rows]
    for a, b in zip(data, data[1:]):
        assert reproduction_report.TruthDifferences(a, b), "a row that changes nothing"


def test_one_period_latency_row():
    """Multi-rate: one inner period beyond the encoders' sample-and-hold → 1 extra step at
    the default 5e-4 s plant step and 2 kHz inner loop; conventional: its own period."""
    from pa10_drake.scenario.scenario import CommandDelaySteps

    s = WithOnePeriodLatency(_Load())
    assert s.controller.latency == 2 * s.robot.plant.time_step
    assert CommandDelaySteps(s) == round(s.controller.inner_period / s.robot.plant.time_step)
    c = WithOnePeriodLatency(_Load(name="conventional"))
    assert CommandDelaySteps(c) == round(c.controller.period / c.robot.plant.time_step)


def test_fig3c_rows_change_one_thing_each_from_the_default():
    """Fig 3c's ablation: the first row is the scenario as it is, every other row differs
    from it (and only the CT rows set the controller, back to ω = 40 rad/s)."""
    from pa10_drake.paper.ablation import FIG3C_ROWS

    fig3c = REPO / "diagrams" / "fig3c_joint_tracking.yaml"
    assert FIG3C_ROWS[0][1] == {}
    for case in ("ijc", "computed_torque"):
        base = ScenarioData(LoadScenario(filename=fig3c, scenario_name=case))
        for label, override in FIG3C_ROWS[1:]:
            if "controller" in override and case != "computed_torque":
                continue
            s = LoadScenario(filename=fig3c, scenario_name=case, scenario_text=DumpYaml(override))
            changed = reproduction_report.TruthDifferences(base, ScenarioData(s))
            if "controller" in override:
                assert s.controller.kp == [4800.0] * 7 and s.controller.ki == [64000.0] * 7
                assert ScenarioData(s)["controller"] != base["controller"], label
            else:
                assert changed, f"{label}: changes nothing"


def _Square(x):
    return {"x": x, "y": x * x}


def test_run_jobs_writes_the_records_and_their_table(tmp_path):
    import json

    from pa10_drake.paper.ablation import RunJobs

    records = RunJobs(_Square, [1, 2, 3], workers=2, out=tmp_path / "t", stem="sq",
                      markdown=lambda rs: " ".join(str(r["y"]) for r in rs))
    assert [r["y"] for r in records] == [1, 4, 9]
    assert json.loads((tmp_path / "t" / "sq.json").read_text()) == records
    assert (tmp_path / "t" / "sq.md").read_text() == "1 4 9"
    assert RunJobs(_Square, [4], workers=1, out=None, stem="sq", markdown=str) == [
        {"x": 4, "y": 16}]

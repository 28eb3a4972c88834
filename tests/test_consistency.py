"""The truth against the real arm (pa10_drake/paper/consistency.py): which swept truths
reproduce the paper's baseline observations, decided from synthetic sweep rows."""

import pytest

from pa10_drake.paper import consistency as C


def _Row(drive, friction, wall, scenario, status="ok", **metrics):
    return {"cell": 0, "scenario": scenario, "status": status, "message": "",
            "columns": {C.DRIVE: drive, C.FRICTION: friction, C.WALL: wall},
            "metrics": {k.replace("__", "."): v for k, v in metrics.items()}}


def _Joint(drive, friction, scenario, per):
    """A joint run whose encoder-side errors are `per` (the link side's are 3× them: the
    observation is decided on the encoders')."""
    return _Row(drive, friction, 2e4, scenario,
                joint_error_encoder_mrad__rms=sum(per) / len(per),
                joint_error_encoder_mrad__per_joint_rms=per,
                joint_error_mrad__per_joint_rms=[3 * x for x in per])


def _Rows():
    """Two truths (drive 0.5 and 1.0) × two walls. At 0.5, CT is worse than IJC on joint 2
    (ratio 0.8 < 2); at 1.0 it halves every joint (ratios 4, 2.5, …). The paper's conventional
    chatters everywhere at 1 kHz (p-p 5 N); at 8 kHz it holds 1 N (p-p 0.4 N) on the stiff
    wall of the 1.0 truth only, and stops on the soft wall of the 0.5 truth."""
    rows = []
    for drive, ct in ((0.5, [0.5, 2.5, 0.5, 0.5, 0.5, 0.5, 0.5]),
                      (1.0, [0.5, 0.8, 0.5, 0.5, 0.5, 0.5, 0.5])):
        rows.append(_Joint(drive, 1.0, C.IJC, [2.0] * 7))
        rows.append(_Joint(drive, 1.0, C.CT, ct))
        for wall in (2e4, 2e5):
            rows.append(_Row(drive, 1.0, wall, C.CONV_1K, force_error_N__peak_to_peak=5.0,
                             force_error_N__contact_loss_fraction=0.3))
            stiff = drive == 1.0 and wall == 2e5
            rows.append(_Row(drive, 1.0, wall, C.CONV_8K,
                             status="contact_force" if drive == 0.5 and wall == 2e4 else "ok",
                             force_error_N__peak_to_peak=0.4 if stiff else 3.0,
                             force_error_N__contact_loss_fraction=0.0))
            rows.append(_Row(drive, 1.0, wall, C.PREDICTIONS[("paper", "fig7")],
                             force_error_N__std=0.5 * drive))
        rows.append(_Row(drive, 1.0, 2e4, C.PREDICTIONS[("tuned", "fig4")],
                         position_error_mm__rms=0.2 * drive))
    return rows


def test_observations_and_consistency_per_truth():
    records = {(r["drive"], r["wall"]): r for r in C.Analyse(_Rows())}
    assert len(records) == 4
    soft_a, soft_b = records[(0.5, 2e4)], records[(0.5, 2e5)]
    # Fig 3c: worst joint 2 / 2.5 = 0.8 at drive 0.5, 2 / 0.8 = 2.5 at 1.0 (one pair, both walls)
    assert soft_a["fig3c"] is False and soft_a["fig3c_worst_joint_ratio"] == pytest.approx(0.8)
    assert soft_b["fig3c_worst_joint_ratio"] == pytest.approx(0.8)
    assert records[(1.0, 2e5)]["fig3c_worst_joint_ratio"] == pytest.approx(2.5)
    # 8 kHz: a stopped run cannot hold 1 N either; p-p 0.4 N holds it
    assert soft_a["fig7c_8kHz"] is True and records[(1.0, 2e5)]["fig7c_8kHz"] is False
    assert [records[k]["consistent"] for k in sorted(records)] == [False, False, True, False]
    # predictions ride along: the wall-dependent one per wall, the free-space one per truth
    assert records[(1.0, 2e5)]["paper_fig7_std"] == pytest.approx(0.5)
    assert records[(1.0, 2e5)]["tuned_fig4_rms"] == pytest.approx(0.2)


def test_marginals_and_markdown_name_the_deciding_parameter():
    records = C.Analyse(_Rows())
    marg = {(p, lvl): fr for p, lvl, fr in C.Marginals(records)}
    assert marg[("drive", 0.5)]["fig3c"] == (0, 2) and marg[("drive", 1.0)]["fig3c"] == (2, 2)
    assert marg[("wall", 2e5)]["fig7c_8kHz"] == (1, 2)
    text = C.ConsistencyMarkdown(records)
    assert text.startswith("1 of 4 swept truths reproduce all three")
    assert "| drive | 1 | 2/2 | 2/2 | 1/2 | 1/2 |" in text
    assert "| Fig 4 true-tip RMS [mm] | — | 0.2 (0.2–0.2) |" in text

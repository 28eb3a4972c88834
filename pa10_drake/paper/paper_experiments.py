"""The paper's experiments (Section III) as scenarios: one `Experiment` per run of the study."""

from __future__ import annotations

from dataclasses import dataclass

DEVICE_KEY = "fig9_contour/compliance_device"


@dataclass(frozen=True)
class Experiment:
    figure: str  # paper figure ("3c", "4", …, "sanity")
    file: str  # diagrams/<file>.yaml
    name: str  # scenario name in the file
    quick_duration: float  # [s] simulated time with --quick

    @property
    def key(self) -> str:
        return f"{self.file}/{self.name}"


# --quick: motion runs stop after part of the move; force runs last long enough for the
# approach (≈ 1.5 s), the 1 s ramp and the 0.5 s settling, plus a short regulation window.
QUICK_MOTION = 1.0  # [s]
QUICK_JOINT = 0.5  # [s]
QUICK_FORCE = 3.8  # [s]
QUICK_DEVICE = 2.5  # [s] (3 mm gap at 5 mm/s, 0.5 s ramp, 0.5 s settling)

EXPERIMENTS = (
    Experiment("3c", "fig3c_joint_tracking", "ijc", QUICK_JOINT),
    Experiment("3c", "fig3c_joint_tracking", "computed_torque", QUICK_JOINT),
    Experiment("4", "fig4_line", "conventional", QUICK_MOTION),
    Experiment("4", "fig4_line", "multirate", QUICK_MOTION),
    Experiment("5", "fig5_star", "conventional_low_speed", QUICK_MOTION),
    Experiment("5", "fig5_star", "multirate_low_speed", QUICK_MOTION),
    Experiment("5", "fig5_star", "conventional_high_speed", QUICK_MOTION),
    Experiment("5", "fig5_star", "multirate_high_speed", QUICK_MOTION),
    Experiment("6", "fig6_null_space", "conventional_null_a", QUICK_MOTION),
    Experiment("6", "fig6_null_space", "conventional_null_b", QUICK_MOTION),
    Experiment("6", "fig6_null_space", "multirate_null_a", QUICK_MOTION),
    Experiment("6", "fig6_null_space", "multirate_null_b", QUICK_MOTION),
    Experiment("7", "fig7_force", "conventional_1N", QUICK_FORCE),
    Experiment("7", "fig7_force", "multirate_1N", QUICK_FORCE),
    Experiment("7", "fig7_force", "conventional_10N", QUICK_FORCE),
    Experiment("7", "fig7_force", "multirate_10N", QUICK_FORCE),
    Experiment("9", "fig9_contour", "multirate", QUICK_FORCE),
    Experiment("9", "fig9_contour", "conventional", QUICK_FORCE),
    Experiment("9", "fig9_contour", "compliance_device", QUICK_DEVICE),
    Experiment("sanity", "fig4_line", "conventional_ideal", QUICK_MOTION),
    Experiment("sanity", "fig4_line", "multirate_ideal", QUICK_MOTION),
    # The paper's own designs, as written (diagrams/fragments/paper_designs.yaml), beside the
    # tuned ones above: the claims are judged on these, the tuned runs shown beside them.
    Experiment("4", "fig4_line", "conventional_paper", QUICK_MOTION),
    Experiment("4", "fig4_line", "multirate_paper", QUICK_MOTION),
    Experiment("5", "fig5_star", "multirate_paper_low_speed", QUICK_MOTION),
    Experiment("5", "fig5_star", "multirate_paper_high_speed", QUICK_MOTION),
    Experiment("6", "fig6_null_space", "multirate_paper_null_a", QUICK_MOTION),
    Experiment("6", "fig6_null_space", "multirate_paper_null_b", QUICK_MOTION),
    Experiment("7", "fig7_force", "conventional_paper_1N", QUICK_FORCE),
    Experiment("7", "fig7_force", "multirate_paper_1N", QUICK_FORCE),
    Experiment("7", "fig7_force", "conventional_paper_10N", QUICK_FORCE),
    Experiment("7", "fig7_force", "multirate_paper_10N", QUICK_FORCE),
    Experiment("7", "fig7_force", "conventional_paper_8kHz_1N", QUICK_FORCE),
    Experiment("7", "fig7_force", "conventional_paper_8kHz_10N", QUICK_FORCE),
    Experiment("9", "fig9_contour", "multirate_paper", QUICK_FORCE),
)

# Each tuned run → the paper's design of the same experiment (the claims' primary runs).
PAPER_RUNS = {
    "fig4_line/conventional": "fig4_line/conventional_paper",
    "fig4_line/multirate": "fig4_line/multirate_paper",
    "fig5_star/multirate_low_speed": "fig5_star/multirate_paper_low_speed",
    "fig5_star/multirate_high_speed": "fig5_star/multirate_paper_high_speed",
    "fig6_null_space/multirate_null_a": "fig6_null_space/multirate_paper_null_a",
    "fig6_null_space/multirate_null_b": "fig6_null_space/multirate_paper_null_b",
    "fig7_force/conventional_1N": "fig7_force/conventional_paper_1N",
    "fig7_force/multirate_1N": "fig7_force/multirate_paper_1N",
    "fig7_force/conventional_10N": "fig7_force/conventional_paper_10N",
    "fig7_force/multirate_10N": "fig7_force/multirate_paper_10N",
    "fig9_contour/multirate": "fig9_contour/multirate_paper",
}
# The conventional OSC at 8 kHz (the paper's ref [15]): no tuned twin.
PAPER_8KHZ_RUNS = {"1N": "fig7_force/conventional_paper_8kHz_1N",
                   "10N": "fig7_force/conventional_paper_8kHz_10N"}

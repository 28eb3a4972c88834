"""The paper's study (Section III) and what explains its numbers.

    paper_experiments.py    the experiment table: one scenario per run of the study
    reproduction.py         RunStudy: the runs, the claims, the report, the figures, docs/
    claims.py               MakeClaims: each claim of the paper decided from the summaries
    reproduction_report.py  the report's markdown from the claims and summaries
    paper_figures.py        one figure per paper figure, from the runs' logs
    ablation.py             which effect of the truth limits which controller (docs/truth.md)
    estimate_error.py       the friction estimate's error against the truth over the study
"""

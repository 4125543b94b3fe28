"""Yardsticks: the IDTMP authors' figures (shared/notes/reference-numbers.md), by discretisation step.

Their plain IDTMP (no classifier), measured on a 2-core machine like ours (2026-12-13): medians over
successful runs. Counts compare directly; seconds only roughly (their code, our machine).
"""

# step (m) -> (locations, solver calls, task s, motion s, total s, plans refined, MP calls)
AUTHORS_CODE_HERE = {
    0.10: (18, 29.5, 1.3, 29.9, 31.0, 24.5, 44),
    0.08: (18, 43.5, 1.6, 35.8, 37.2, 38.5, 64),
    0.06: (34, 45.0, 3.7, 65.5, 68.9, 40.0, 78),
    0.04: (74, 85.0, 10.6, 97.3, 107.9, 80.0, 149),
    0.02: (346, 360.0, 202.2, 464.2, 666.7, 355.0, 644.5),
}

def authors_here(resolution: float):
    """The authors' plain-IDTMP medians on our machine at this step, or None."""
    for step, row in AUTHORS_CODE_HERE.items():
        if abs(step - resolution) < 1e-9:
            return row
    return None


# The paper's Table I (NFC on a 0.5 x 0.5 m window; DVH on 0.8 x 0.6 m and 1.6 x 1.2 m desktops) and, for
# the NFC, the held-out rates its text gives (threshold 0.5). None: the paper gives no figure.
# model -> (pixels, RAM GB per 10k samples, query ms, parameters, training s per 10k samples,
#           accuracy, false feasible, false infeasible)
PAPER_TABLE_I = {
    "nfc": ((100, 100), 0.19, 0.038, 28_601, 3.0, 0.936, 0.0365, 0.0274),
    "dvh": ((160, 120), 0.36, 0.045, 42_201, 5.2, None, None, None),
    "dvh_wide": ((320, 240), 1.43, 0.092, 134_201, 22.5, None, None, None),
}

"""The paper's A, C, Q and R (§4.1–4.2, Case 2) are the ones the code uses (issue 21).

The values as the paper prints them are transcribed below, each with where it is printed; where the seed text of
the paper is available (``../shared/seeds/``, not shipped to users) the transcription itself is checked against the
text. The seed text is a flattened PDF: minus signs and superscripts are lost ("10 8" is 10^-8, "Δ t" in row 3 of A
is −Δt, the "1" in row 1 of C is −1), which the parser restores from the equations around them (x = [ROP, Δz_bit,
ΔL_dyn, β_d]: ΔL_dyn(t+1) = ΔL_dyn(t) − β_d Δt; MD̃ = Δz_bit − ΔL_dyn).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from drill_env.estimation.rop_kf import PAPER_DT_S, RopKalmanFilter, rop_model

SEED = (
    Path(__file__).resolve().parents[2]
    / ".."
    / "shared"
    / "seeds"
    / "rop_estimation_with_parameter_correction.txt"
)

DT = 0.01  # §5.2: "a time step of 0.01 s"
# §4.1, the state transition matrix A, with x = [ROP, Δz_bit, ΔL_dyn, β_d]
PAPER_A = np.array([[1, 0, 0, 0], [DT, 1, 0, 0], [0, 0, 1, -DT], [0, 0, 0, 1]], dtype=float)
# §4.1, the measurement matrix C: y = [MD̃, ΔL_dyn]
PAPER_C = np.array([[0, 1, -1, 0], [0, 0, 1, 0]], dtype=float)
# §5.2, Case 2: Q = diag(10^-8, 10^-7.5, 10^-1, 10^-9), R = diag(10^-4, 10^-3)
PAPER_Q = np.diag([1e-8, 10**-7.5, 1e-1, 1e-9])
PAPER_R = np.diag([1e-4, 1e-3])


def test_the_code_uses_the_papers_matrices():
    A, C, Q, R = rop_model(DT)
    assert PAPER_DT_S == DT
    np.testing.assert_array_equal(A, PAPER_A)
    np.testing.assert_array_equal(C, PAPER_C)
    np.testing.assert_allclose(Q, PAPER_Q, rtol=1e-15, atol=0.0)
    np.testing.assert_allclose(R, PAPER_R, rtol=1e-15, atol=0.0)
    kf = RopKalmanFilter(dt_s=DT)  # the class defaults to the same (None = the paper's)
    np.testing.assert_allclose(kf.Q, PAPER_Q, rtol=1e-15, atol=0.0)
    np.testing.assert_allclose(kf.R, PAPER_R, rtol=1e-15, atol=0.0)


def _numbers(text: str, name: str) -> list[str]:
    m = re.search(rf"(?m)^{name} = ([0-9Δt. ]+?)\s*[.,]", text)
    assert m, f"{name} not found in the paper's text"
    return m.group(1).replace("Δ t", "Δt").split()


def _diag_exponents(tokens: list[str], n: int) -> list[float]:
    """'10 8 0 0 0 0 10 7.5 …' (10^-8 on the diagonal, zeros elsewhere) → [-8, -7.5, …]."""
    exps, it = [], iter(tokens)
    for i in range(n):
        for j in range(n):
            tok = next(it)
            if i == j:
                assert tok == "10", tokens
                exps.append(-float(next(it)))
            else:
                assert tok == "0", tokens
    return exps


@pytest.mark.skipif(
    not SEED.is_file(), reason="the paper's seed text (../shared/seeds) is not in this checkout"
)
def test_the_transcription_matches_the_papers_text():
    text = SEED.read_text(encoding="utf-8")
    q = re.search(r"Q = ([0-9. ]+?) , R = ([0-9. ]+?) \.", text)
    assert q, "Case 2's Q and R not found"
    np.testing.assert_allclose(np.diag(PAPER_Q), [10.0**e for e in _diag_exponents(q.group(1).split(), 4)])
    np.testing.assert_allclose(np.diag(PAPER_R), [10.0**e for e in _diag_exponents(q.group(2).split(), 2)])
    a = _numbers(text, "A")
    signs_a = np.ones((4, 4))
    signs_a[2, 3] = -1.0  # ΔL_dyn(t+1) = ΔL_dyn(t) − β_d Δt: the minus is lost in the text
    printed_a = np.array([DT if t == "Δt" else float(t) for t in a]).reshape(4, 4) * signs_a
    np.testing.assert_array_equal(printed_a, PAPER_A)
    c = _numbers(text, "C")
    signs_c = np.ones((2, 4))
    signs_c[0, 2] = -1.0  # MD̃ = Δz_bit − ΔL_dyn
    np.testing.assert_array_equal(np.array([float(t) for t in c]).reshape(2, 4) * signs_c, PAPER_C)
    assert "time step of 0.01 s" in text

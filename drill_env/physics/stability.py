"""Linear stability of the steady state of the lumped RGD model (docs/physics.md §A.6).

Perturbing X = V0 t + x0 + x, Φ = Ω0 t + φ0 + φ about the sliding steady state, with k_w = n ζ ε a,
k_t = ½ n ε a², r = V0/Ω0, τ0 = 2π/(n Ω0) and E(s) = 1 − e^{−s τ0}, gives the characteristic equation

    det | M s² + C_a s + K_a + k_w E        −k_w r E                 |
        | k_t E                              I s² + C_t s + K_t − k_t r E | = 0

(the friction terms are constant while sliding and drop out). The rightmost root is found by a pseudospectral
(Chebyshev collocation) discretisation of the delay equation's infinitesimal generator for a first guess
(Breda, Maset & Vermiglio 2005), polished by Newton's method on the determinant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drill_env.params import LumpedModel, paper_table2


@dataclass(frozen=True)
class LinearModel:
    """Coefficients of the linearised delay equation about the steady state."""

    m: float  # [kg]
    inertia: float  # [kg·m²]
    k_a: float  # [N/m]
    k_t: float  # [N·m/rad]
    c_a: float  # [N·s/m]
    c_t: float  # [N·m·s/rad]
    k_w: float  # [N/m] axial cutting stiffness n ζ ε a
    k_tc: float  # [N] torsional cutting coefficient ½ n ε a²  (torque per metre of depth of cut)
    r: float  # [m/rad] V0/Ω0
    tau0: float  # [s] steady delay 2π/(n Ω0)
    axial_mode: str

    def matrix(self, s: complex) -> np.ndarray:
        """Δ(s), the 2×2 characteristic matrix."""
        e = 1.0 - np.exp(-s * self.tau0)
        if self.axial_mode == "spring":
            a11 = self.m * s * s + self.c_a * s + self.k_a + self.k_w * e
        else:  # WOB-controlled RGD: no axial spring or damping
            a11 = self.m * s * s + self.k_w * e
        return np.array(
            [
                [a11, -self.k_w * self.r * e],
                [self.k_tc * e, self.inertia * s * s + self.c_t * s + self.k_t - self.k_tc * self.r * e],
            ],
            dtype=complex,
        )

    def dmatrix(self, s: complex) -> np.ndarray:
        """dΔ/ds."""
        de = self.tau0 * np.exp(-s * self.tau0)
        a11 = 2 * self.m * s + (self.c_a if self.axial_mode == "spring" else 0.0) + self.k_w * de
        return np.array(
            [
                [a11, -self.k_w * self.r * de],
                [self.k_tc * de, 2 * self.inertia * s + self.c_t - self.k_tc * self.r * de],
            ],
            dtype=complex,
        )

    def characteristic(self, s: complex) -> complex:
        """det Δ(s)."""
        return complex(np.linalg.det(self.matrix(s)))

    def generator_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """(A0, A1) of y' = A0 y(t) + A1 y(t − τ0), y = [x, φ, ẋ, φ̇]."""
        ka = self.k_a if self.axial_mode == "spring" else 0.0
        ca = self.c_a if self.axial_mode == "spring" else 0.0
        a0 = np.zeros((4, 4))
        a1 = np.zeros((4, 4))
        a0[0, 2] = a0[1, 3] = 1.0
        a0[2] = [-(ka + self.k_w) / self.m, self.k_w * self.r / self.m, -ca / self.m, 0.0]
        a0[3] = [
            -self.k_tc / self.inertia,
            (-self.k_t + self.k_tc * self.r) / self.inertia,
            0.0,
            -self.c_t / self.inertia,
        ]
        a1[2] = [self.k_w / self.m, -self.k_w * self.r / self.m, 0.0, 0.0]
        a1[3] = [self.k_tc / self.inertia, -self.k_tc * self.r / self.inertia, 0.0, 0.0]
        return a0, a1


def linearize(
    top_speed_m_per_s: float,
    rotary_speed_rad_per_s: float,
    rock_energy_pa: float,
    params: LumpedModel | None = None,
) -> LinearModel:
    """Linearised model about the steady state for imposed V0, Ω0 and ε (docs/physics.md §A.6)."""
    model = paper_table2() if params is None else params
    if not rotary_speed_rad_per_s > 0.0:
        raise ValueError(f"rotary_speed_rad_per_s must be > 0, got {rotary_speed_rad_per_s!r}")
    s, b = model.string, model.bit
    n = b.n_blades
    return LinearModel(
        m=s.mass_kg,
        inertia=s.inertia_kg_m2,
        k_a=s.axial_stiffness_n_per_m,
        k_t=s.torsional_stiffness_nm_per_rad,
        c_a=s.axial_damping_n_s_per_m,
        c_t=s.torsional_damping_nm_s_per_rad,
        k_w=n * b.zeta * rock_energy_pa * b.radius_m,
        k_tc=0.5 * n * rock_energy_pa * b.radius_m**2,
        r=top_speed_m_per_s / rotary_speed_rad_per_s,
        tau0=2.0 * math.pi / (n * rotary_speed_rad_per_s),
        axial_mode=model.axial_mode,
    )


def _cheb(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev differentiation matrix and nodes on [−1, 1] (Trefethen, Spectral Methods in MATLAB, cheb.m)."""
    x = np.cos(np.pi * np.arange(n + 1) / n)
    c = np.ones(n + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(n + 1)
    dx = x[:, None] - x[None, :]
    d = np.outer(c, 1.0 / c) / (dx + np.eye(n + 1))
    d -= np.diag(d.sum(axis=1))
    return d, x


def collocation_roots(lin: LinearModel, n_nodes: int = 40) -> np.ndarray:
    """Eigenvalues of the pseudospectral discretisation of the delay equation's generator (approximate roots)."""
    a0, a1 = lin.generator_matrices()
    d, _ = _cheb(n_nodes)
    # map θ ∈ [−τ, 0] ↔ x ∈ [−1, 1] by θ = τ (x − 1)/2; node 0 is θ = 0, node N is θ = −τ
    dth = d * (2.0 / lin.tau0)
    k = a0.shape[0]
    big = np.kron(dth, np.eye(k))
    big[:k, :] = 0.0
    big[:k, :k] = a0
    big[:k, -k:] = a1
    return np.linalg.eigvals(big)


def newton_root(lin: LinearModel, s0: complex, tol: float = 1e-12, max_iter: int = 50) -> complex:
    """Newton on det Δ(s) with d/ds det Δ = det Δ · tr(Δ⁻¹ Δ')."""
    s = complex(s0)
    for _ in range(max_iter):
        mat = lin.matrix(s)
        det = np.linalg.det(mat)
        if det == 0:
            return s
        corr = 1.0 / np.trace(np.linalg.solve(mat, lin.dmatrix(s)))
        s -= corr
        if abs(corr) < tol * max(1.0, abs(s)):
            return s
    raise RuntimeError(f"newton_root: no convergence from s0 = {s0}")


def rightmost_root(lin: LinearModel, n_nodes: int = 40, n_candidates: int = 8) -> complex:
    """Rightmost characteristic root (largest real part; the upper-half-plane member of a conjugate pair)."""
    guesses = collocation_roots(lin, n_nodes)
    guesses = guesses[np.argsort(-guesses.real)][: 2 * n_candidates]
    roots = []
    for g in guesses:
        try:
            r = newton_root(lin, g)
        except (RuntimeError, np.linalg.LinAlgError):
            continue
        roots.append(r)
    if not roots:
        raise RuntimeError("rightmost_root: Newton failed from every collocation guess")
    roots_arr = np.array(roots)
    best = roots_arr[np.argmax(roots_arr.real + 1e-9 * roots_arr.imag)]
    return complex(best.real, abs(best.imag))

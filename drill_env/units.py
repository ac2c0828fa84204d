"""Unit constants: SI inside, driller's units at the edges (DESIGN.md "Conventions").

Multiply an SI value by the constant to get the named unit, divide to come back:
``rop_m_per_h = v_m_per_s * M_PER_H``, ``omega_rad_per_s = rpm * RPM``.
"""

from __future__ import annotations

import math

M_PER_H = 3600.0  # [m/h per m/s] and [s per h]
S_PER_H = 3600.0  # [s/h]
RPM = 2.0 * math.pi / 60.0  # [rad/s per rpm]
KN = 1e3  # [N per kN]
KNM = 1e3  # [N·m per kN·m]
MPA = 1e6  # [Pa per MPa]
MM = 1e-3  # [m per mm]
MM_PER_M = 1e3  # [mm per m]

__all__ = ["KN", "KNM", "MM", "MM_PER_M", "MPA", "M_PER_H", "RPM", "S_PER_H"]

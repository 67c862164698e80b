"""The one unit system of pfcmc: millimetre, newton, megapascal, second.

=================  =====================  ==========================================
quantity           unit                   note
=================  =====================  ==========================================
length             mm                     all geometry, film thickness, drop height
force              N
stress, modulus    MPa (= N/mm^2)         |E*|, Prony G_i are converted from Pa
time               s
frequency          Hz                     angular frequency omega = 2 pi f in rad/s
mass               t (tonne = 1e3 kg)     consistent with N = t mm / s^2
density            t/mm^3                 user input in kg/m^3 is converted with
                                          :data:`KG_PER_M3`
angle              degree                 stored angles (theta_N, rotation)
area fraction      % or 1                 stated per variable in ``units``
=================  =====================  ==========================================

Inside the rigid-body engine (pymunk) the deposition stage works in mm-kg-s
(gravity 9810 mm/s^2); only geometry leaves that stage, so the choice of mass
unit there does not leak. Every stored variable carries a ``units`` attribute
with the strings below (UDUNITS spelling, as CF conventions ask).
"""
from __future__ import annotations

#: gravity in mm/s^2
GRAVITY_MM_S2 = 9810.0
#: 1 Pa in MPa
PA = 1e-6
#: 1 kg/m^3 in t/mm^3
KG_PER_M3 = 1e-12
#: 1 kg/m^3 in kg/mm^3 (pymunk stage, mm-kg-s)
KG_PER_M3_IN_KG_PER_MM3 = 1e-9

LENGTH = "mm"
AREA = "mm2"
STRESS = "MPa"
TIME = "s"
FREQUENCY = "Hz"
ANGLE = "degree"
PERCENT = "%"
DIMENSIONLESS = "1"
DENSITY_INPUT = "kg m-3"

"""Stage D2, the FE dynamic-modulus test: |E*| and phase angle from a mesh (modulus: :func:`solve`),
the phases' constitutive laws (materials), the element matrices (elasticity), the time-domain reference
(timedomain) and the fidelity presets (presets). The sparse linear algebra behind the solve is in
:mod:`pfcmc.fem.linalg`. Units: mm, N, MPa, s, Hz."""

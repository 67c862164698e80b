"""Stage C, the microstructure: the mortar coating and the contact layer between touching stones
(coating), stone-stone contacts (contacts), the contact network (network) and the metrics AV, CN, FA,
ACL, theta_N (metrics). Geometry only (shapely). Units: mm, degree."""

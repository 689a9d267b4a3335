"""Independent validation of the Exudyn bogie model.

`validation.reference_ode` is a hand-derived implementation of the 21-DOF bogie-on-rig model of
`model/MODEL.md` (own kinematics, mass matrix, suspension, contact search and creepages; it shares
only the validated force laws of `contact.hertz`, `contact.kalker` and `contact.fastsim`).
`validation.crosscheck` runs both implementations and compares statics, linearized modes, time
histories and axle-box spectra against fixed tolerances.
"""

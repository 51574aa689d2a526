# Seated-human model parameters of Fleury & Mistrot (2006), Table 2 (fore-and-aft, 87 kg subject).
# Masses M1, M2 [kg]; K1 [N/m], C1 [N.s/m] (lower body to seat); K2 [N.m/rad], C2 [N.m.s/rad]
# (hinge at the pelvis); L [m] height of the upper-body centre of gravity above the hinge.
# The backrest extension (Mi [kg], K3 [N/m], C3 [N.s/m]) is printed once in Table 2 and applies
# to every surface.
surfaces:
  flat_rigid:
    description: flat rigid surface
    lower_mass: 31.0
    k1: 9585.0
    c1: 306.0
    upper_mass: 49.0
    k2: 50.0
    c2: 32.0
    cg_height: 0.4
  rigid_foam_20mm:
    description: flat rigid surface covered with 20 mm foam
    lower_mass: 31.0
    k1: 9125.0
    c1: 272.0
    upper_mass: 49.0
    k2: 50.0
    c2: 28.0
    cg_height: 0.4
  industrial_seat:
    description: industrial seat
    lower_mass: 31.0
    k1: 13605.0
    c1: 258.0
    upper_mass: 49.0
    k2: 50.0
    c2: 37.0
    cg_height: 0.4
backrest:
  transferred_mass: 32.0
  k3: 14760.0
  c3: 340.0

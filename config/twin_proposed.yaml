# The paper's proposed suspension (§5.2): 3400 N/m, 600 N.s/m, +/-20 mm stroke.
# ROS 2 parameters-file format.
twin:
  ros__parameters:
    seat:
      mass: 15.0  # [kg]
    suspension:
      stiffness: 3400.0  # [N/m]
      damping: 600.0  # [N.s/m]
      friction_coefficient: 0.07
      stroke: 0.02  # [m]
      end_stop_stiffness: 38000.0  # [N/m]
      end_stop_damping: 0.0  # [N.s/m]
      damping_asymmetry: 0.0
      locked: false
    body:
      lower_mass: 31.0  # [kg]
      upper_mass: 49.0  # [kg]
      k1: 13605.0  # [N/m]
      c1: 258.0  # [N.s/m]
      k2: 50.0  # [N.m/rad]
      c2: 37.0  # [N.m.s/rad]
      cg_height: 0.4  # [m]
      depth: 0.0  # [m]
      gravity: false
      softening: 0.0  # [1/m^2]
    posture:
      backrest: 'off'
      hands_on_wheel: false
      feet_on_footrest: false
      footrest_mass: 7.0  # [kg]
    backrest:
      k3: 14760.0  # [N/m]
      c3: 340.0  # [N.s/m]
      transferred_mass: 32.0  # [kg]

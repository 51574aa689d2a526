"""seat_twin: digital twin of a fore-and-aft seat-suspension vibration test rig.

Layout (the physics core never imports rclpy):

- ``seat_twin.model``     seated human + suspension: parameters, linear frequency response,
                          nonlinear time stepper (Fleury & Mistrot 2006, eqs. (1)-(6), Table 2)
- ``seat_twin.iso2631``   ISO 2631-1:1997 weightings, rms / running rms / VDV, A(8), SEAT
- ``seat_twin.design``    suspension design constraints of the paper's section 5.2
- ``seat_twin.identify``  apparent-mass estimation and model fitting (sections 3, 4.2)
- ``seat_twin.gap``       sim-to-real gap diagnosis
- ``seat_twin.bags``      rosbag2 reading/writing (rosbags), synthesised recordings
- ``seat_twin.nodes``     rclpy nodes: thin shells over the core
- ``seat_twin.cli``       the ``seat-twin`` command: thin shell over the core

Sign convention everywhere: x is fore-and-aft, positive forward; SI units.
"""
from seat_twin._version import __version__

__all__ = ['__version__']

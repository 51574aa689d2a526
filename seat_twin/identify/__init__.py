"""Apparent-mass measurement and model identification (Fleury & Mistrot 2006, §3.1, §4.2).

ROS-free. :mod:`~seat_twin.identify.spectra` estimates the complex apparent mass F/a of a
shaker test (H1, coherence, seat-alone subtraction); :mod:`~seat_twin.identify.fit` fits the
seated-human model to it (coherence-weighted complex least squares, standard errors);
:mod:`~seat_twin.identify.shaker` makes synthetic shaker tests (the bundled ``bags/shaker_*``);
:mod:`~seat_twin.identify.plot` draws the figures.
"""

"""Exception types of seat_twin.

Every error says which thing (file, topic, parameter) was wrong, what was expected and what was
seen. They subclass the builtins so callers may catch ``ValueError`` / ``OSError`` as usual.
"""


class SeatTwinError(Exception):
    """Base class of all seat_twin errors."""


class ParameterError(SeatTwinError, ValueError):
    """A model or analysis parameter is invalid (names the parameter and the bad value)."""


class SignalError(SeatTwinError, ValueError):
    """A signal is unusable: empty, non-finite samples, wrong rate, too short, mismatched."""


class BagError(SeatTwinError, OSError):
    """A bag is missing, malformed, or lacks a requested topic (lists the topics present)."""

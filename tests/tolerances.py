"""Named tolerances for the whole test suite, in one place (units in the names' docs)."""

FK_AGREEMENT = 1e-12
"""DH product vs Pinocchio vs yourdfpy FK agreement [m] and [rad]."""

TEXTBOOK = 1e-4
"""Published poses printed to 4 decimals: rounding of value and of -0.15005 [m]."""

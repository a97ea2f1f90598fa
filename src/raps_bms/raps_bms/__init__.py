"""RAPS traction pack (Li-ion eq. 6-13 of seed 002, Rint eq. 3-37..3-41 of seed 000) and its BMS."""

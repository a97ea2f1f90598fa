"""RAPS plant: vehicle dynamics, traction drive, braking chopper and diesel generator models and nodes."""

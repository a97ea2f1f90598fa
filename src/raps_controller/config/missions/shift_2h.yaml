# The 2-hour duty of an 8-hour shift, seed 002 Table 2:
#   30 traction starts / 30 min traction work / 30 traction stops,
#   60 equipment movements (40 min), 25 stops for work execution (50 min).
# Derived phase values:
#   traction run: 30 min / 30 runs = 60 s each, start and stop included, so that the shift is the
#     2 h of Table 2 (30 + 40 + 50 min). At 9 km/h = 2.5 m/s, accelerating at 0.27 m/s² (seed 002
#     §2: 0 -> 9 km/h in 9 s) and braking at the supervisor's 0.5 m/s² service deceleration:
#     distance = 2.5 * (60 - 2.5/(2*0.27) - 2.5/(2*0.5)) = 2.5 * 52.870 = 132.2 m.
#   equipment movement: 40 min / 60 = 40 s; work stop: 50 min / 25 = 120 s.
# Interleaving (Table 2 gives only counts): each run is followed by an equipment movement (deploy),
# a work stop and a second equipment movement (stow); 25 of the 30 runs have a work stop, spread
# evenly: 5 blocks of 6 runs, the sixth run of a block without a work stop.
mission:
  name: shift_2h
  description: "seed 002 Table 2: 30 traction runs, 60 equipment movements, 25 work stops (2 h)"
  gradient_permille: 0.0
  phases:
    - repeat: 5
      phases:
        - repeat: 5
          phases:
            - {kind: traction, name: run, speed_mps: 2.5, distance_m: 132.2}
            - {kind: equipment, name: deploy, duration_s: 40.0}
            - {kind: work_stop, name: work, duration_s: 120.0}
            - {kind: equipment, name: stow, duration_s: 40.0}
        - {kind: traction, name: run, speed_mps: 2.5, distance_m: 132.2}
        - {kind: equipment, name: deploy, duration_s: 40.0}
        - {kind: equipment, name: stow, duration_s: 40.0}

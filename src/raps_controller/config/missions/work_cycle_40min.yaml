# The 40-minute work cycle of the experimental test (seed 002 §5, Fig. 5, 11, 12): one third of the
# 2-hour pattern of Table 2 (see shift_2h.yaml for the derivation of the phase values).
#   10 traction runs of 60 s (132.2 m at 2.5 m/s), 20 equipment movements of 40 s,
#   25/3 = 8.33 work stops: rounded to 8, their total time kept at one third of 50 min
#   (16 min 40 s = 1000 s), so each lasts 1000 s / 8 = 125 s. Total 10 + 13.33 + 16.67 = 40 min.
# Interleaving as in shift_2h: 2 blocks of 5 runs, the fifth run of a block without a work stop.
mission:
  name: work_cycle_40min
  description: "40-minute work cycle: one third of seed 002 Table 2 (10 runs, 20 equipment movements, 8 work stops)"
  gradient_permille: 0.0
  phases:
    - repeat: 2
      phases:
        - repeat: 4
          phases:
            - {kind: traction, name: run, speed_mps: 2.5, distance_m: 132.2}
            - {kind: equipment, name: deploy, duration_s: 40.0}
            - {kind: work_stop, name: work, duration_s: 125.0}
            - {kind: equipment, name: stow, duration_s: 40.0}
        - {kind: traction, name: run, speed_mps: 2.5, distance_m: 132.2}
        - {kind: equipment, name: deploy, duration_s: 40.0}
        - {kind: equipment, name: stow, duration_s: 40.0}

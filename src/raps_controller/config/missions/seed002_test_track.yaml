# The prototype's test track (seed 002 §5 and §6): "the size of the track section is approximately
# 20 m and has a slope of 0%", the speed setpoint at 9 km/h and "the electric braking from 9 Km/h to 0".
# The efficiency of eq. 26 and Fig. 14 was measured there. At 0.27 m/s² (0 -> 9 km/h in 9 s, seed 002
# §4.1) the acceleration takes 11.6 m and the supervisor's 0.5 m/s² brake 6.25 m, so each 20 m run
# is an acceleration to 9 km/h, about 2 m of cruise and a stop: at 9 km/h the drive is ending an
# acceleration, not cruising. Assumed (the seed gives no counts or pauses for these runs): 10 runs
# with a 20 s pause between them; the track's reversals are not modelled (on the flat a run back
# is the same run).
mission:
  name: seed002_test_track
  description: "seed 002 §5 test track: 10 runs of 20 m at 9 km/h on the flat (the eq. 26 / Fig. 14 efficiency test)"
  gradient_permille: 0.0
  phases:
    - repeat: 10
      phases:
        - {kind: traction, name: run, speed_mps: 2.5, distance_m: 20.0}
        - {kind: work_stop, name: pause, duration_s: 20.0}

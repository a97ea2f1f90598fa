# Fleet interface of one vehicle: the track on the site map, the chargers on the track, how tasks run.
# ROS 2 parameter-file format (the task server's --params-file; raps_fleet.fleet_config.fleet_setup reads the
# same sections from a vehicle configuration). Every value carries its source or says "assumption".
/**:
  ros__parameters:
    # --- track_map (owner: fleet): the track as a polyline of (chainage, x, y) on the site map ---
    track_map:
      # assumption: a straight 2 km track along the map's x axis from the origin (a site gives its
      # surveyed centreline); VDA 5050 agvPosition and nodePosition use this map
      map_id: site
      chainage_m: [0.0, 2000.0]
      x_m: [0.0, 2000.0]
      y_m: [0.0, 0.0]
      # assumption: map rounding; a rail vehicle stands on the centreline
      max_offset_m: 2.0
    # --- chargers (owner: fleet): parallel arrays, one entry per charger ---
    chargers:
      charger_id: [depot, plug_in]
      # assumption: the depot at the start of the track, the plug-in point at a work site
      chainage_m: [0.0, 1000.0]
      # depot: assumption, 32 A IEC 60309 three-phase socket at 380 VAC (seed 002 §2's AC/DC path):
      # sqrt(3) * 380 * 32 = 21 062 W; plug_in: assumption, seed 000 Fig. 3.1 plug-in charging from a
      # 230 V 16 A single-phase socket = 3 680 W
      ac_power_w: [21062.0, 3680.0]
      # depot: genset.rectifier_efficiency (seed 002 §2 AC/DC); plug_in: assumption, small on-board charger
      efficiency: [0.96, 0.92]
    # --- tasks (owner: fleet) ---
    tasks:
      # seed 002 Table 1: 9 km/h, the maximum speed in working mode
      default_speed_mps: 2.5
      max_speed_mps: 2.5
      # assumption: a stop within half a metre of the target counts as arrived
      arrival_tolerance_m: 0.5
      # assumption: the charging cable reaches 2 m
      charger_reach_m: 2.0
      # seed 000: the overnight charge goes to 95 %
      default_target_soc: 0.95
      # assumption: a drive standing a minute short of its target has failed
      stall_timeout_s: 60.0
      # assumption: the forecast ignores regeneration and pack losses, which partly cancel
      energy_margin: 0.1
      # assumption
      max_queued_tasks: 8

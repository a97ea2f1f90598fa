# APLA100-E vehicle configuration: the one file read by the in-process engine and by every node
# (ROS 2 parameter-file format; each node declares the sections it needs).
# Every value carries its source: a seed table or equation, "derived: ..." or "calibrated: ...".
# seed 002 = Design Procedure and Testing for the Electrification of a Maintenance Railway Vehicle
# seed 000 = Regenerative Auxiliary Power System (RAPS), modelling and configuration
/**:
  ros__parameters:
    # --- vehicle (owner: plant models) ---
    # --- track (owner: plant models) ---
    # --- drive (owner: plant models) ---
    # --- chopper (owner: plant models) ---
    # --- genset (owner: plant models) ---
    # --- battery (owner: battery/BMS) ---
    # --- bms (owner: battery/BMS) ---
    # --- loads (owner: controller) ---
    # --- supervisor (owner: controller) ---
    # --- sim (owner: controller): step_s, seed ---

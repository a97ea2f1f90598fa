# APLA100-E vehicle configuration: the one file read by the in-process engine and by every node
# (ROS 2 parameter-file format; each node declares the sections it needs).
# Every value carries its source: a seed table or equation, "derived: ..." or "calibrated: ...".
# seed 002 = Design Procedure and Testing for the Electrification of a Maintenance Railway Vehicle
# seed 000 = Regenerative Auxiliary Power System (RAPS), modelling and configuration
/**:
  ros__parameters:
    # --- vehicle (owner: plant models) ---
    vehicle:
      # derived: seed 002 §4.1 adhesion limit 38 808 N = 0.18 * M * 9.81 -> M = 38808 / 1.7658 = 21 977.6 kg
      mass_kg: 21977.6
      # assumed: seed 002 eq. 1 uses an "equivalent mass" but gives no rotating-mass allowance; 1.0 keeps
      # eq. 1 as printed (an allowance of ~1.13 would be needed to reproduce its 179 Nm start torque)
      rotating_mass_factor: 1.0
      # derived: seed 002 §4.1 total resistance 8 197 N at 35 permille and 9 km/h (2.5 m/s):
      # R_g = M g sin(atan 0.035) = 7 541.4 N, R_a = 0.5*1.225*0.8*10.35*2.5^2 = 31.7 N,
      # R_r = 8197 - 7541.4 - 31.7 = 623.9 N = C_rr * M g cos(atan 0.035) -> C_rr = 0.00290
      rolling_resistance_coeff: 0.0029
      # assumed: blunt box-shaped rail vehicle (the resistance at <= 9 km/h is insensitive to it: 32 N)
      drag_coeff: 0.8
      # derived: upper bound max width 3.00 m x max height 3.45 m (seed 002 Table 1)
      frontal_area_m2: 10.35
      # assumed: ISA sea level, 15 °C
      air_density_kgpm3: 1.225
      # seed 002 §4.1 (one driven axle)
      adhesion_coeff: 0.18
      # derived: seed 002 §4.1 gets 38 808 N = 0.18 * M * g from the whole mass, so the whole weight
      # counts as adhesive although only one axle is driven (Table 1 allows 16 t per axle)
      adhesive_weight_share: 1.0
      # seed 002 (the value that reproduces 38 808 N with 0.18)
      gravity_mps2: 9.81
      # assumption: the traction control never lets the vehicle roll against its (forward) direction:
      # standing, a backward push is held up to the adhesion limit (vehicle_dynamics.py)
      rollback_protection: true
      # assumption: a run starts standing at chainage 0, the depot with its charger (raps_fleet
      # chargers.py); the initial condition of the position, as battery.initial_soc is of the charge.
      # A fleet file gives each vehicle its own (--set vehicle.initial_position_m=X for one run)
      initial_position_m: 0.0
    # --- track (owner: plant models) ---
    track:
      # seed 002 §3.1 studies 0, +-10 and +-35 (written "%", only per mille fits its 8 197 N); a mission's
      # gradient overrides it; the experimental test track was flat (seed 002 §5)
      gradient_permille: 0.0
      # optional piecewise-constant profile (omitted here: a ROS 2 parameter file cannot hold an empty
      # array): profile_position_m: [m, ...] and profile_gradient_permille: [permille, ...]; from
      # profile_position_m[i] on the gradient is profile_gradient_permille[i]
    # --- drive (owner: plant models) ---
    drive:
      # seed 002 §4.1
      gear_ratio: 41.0
      # seed 002 eq. 15 (both directions)
      gearbox_efficiency: 0.95
      # derived: seed 002 eq. 17, r = v * tau / omega = 2.5 * 41 / (2094 * 2 pi / 60) = 0.4674 m
      # (eq. 16 with this r gives 465.7 Nm, the seed prints 473 Nm: 1.6 % apart)
      wheel_radius_m: 0.4674
      # seed 002 eq. 16 (the motor's peak torque)
      motor_max_torque_nm: 473.0
      # seed 002 §4.1: "an electric motor with a rated power of 25 kW was chosen"
      motor_rated_power_w: 25000.0
      # derived: inverter peak 60 kW (Table 3) x ~0.93 drive efficiency at full power -> 56 kW at the
      # shaft; base speed = 56 kW / 473 Nm = 118.4 rad/s (1 131 rpm); the motor is rated 25 kW continuous
      motor_peak_power_w: 56000.0
      # assumed: 6 000 rpm, typical for a 25 kW IPM machine (25.8 km/h at the wheel; the gearbox must be
      # disengaged for the 100 km/h towed transfer, seed 002 Table 1)
      motor_max_speed_radps: 628.3
      # seed 002 eq. 17-18: eta_EM = 0.96 at 2 094 rpm (219.28 rad/s) and P_EM = 21.57 kW
      motor_calibration_speed_radps: 219.28
      # derived: 21 570 W / 219.28 rad/s = 98.37 Nm
      motor_calibration_torque_nm: 98.37
      # seed 002 eq. 18
      motor_calibration_efficiency: 0.96
      # assumed split of the 899 W loss at that point (part load of an IPM machine): copper 35 %,
      # iron 35 %, friction/windage 20 %, constant 10 %
      motor_copper_loss_share: 0.35
      motor_iron_loss_share: 0.35
      motor_mechanical_loss_share: 0.2
      # assumed: between hysteresis (omega^1) and eddy-current (omega^2) iron loss
      motor_iron_loss_exponent: 1.5
      # seed 002 Table 3
      inverter_peak_power_w: 60000.0
      # seed 002 Table 3
      inverter_continuous_power_w: 35000.0
      # assumed: the 60 s scale of the peak ratings in seed 002 Table 4
      inverter_thermal_time_constant_s: 60.0
      # seed 002 eq. 19 (0.98), taken at the continuous power; Fig. 6 is flat there
      inverter_efficiency: 0.98
      # assumed split of the 714 W loss at 35 kW: switching 30 %, conduction 40 %, resistive 30 %
      # (gives 0.935 at 10 % load and 0.979 at 22.5 kW, the Fig. 6 shape)
      inverter_constant_loss_share: 0.3
      inverter_linear_loss_share: 0.4
      # assumed: torque falls linearly to zero at 200 V below the 250 V of Table 3
      inverter_min_voltage_v: 200.0
      # seed 002 Table 3 (full torque current available 250 V to 720 V)
      inverter_full_torque_min_voltage_v: 250.0
      inverter_full_torque_max_voltage_v: 720.0
      # seed 002 Table 3 (torque falls linearly to zero from 720 V to 780 V: assumed shape)
      inverter_max_voltage_v: 780.0
      # derived: vehicle adhesion_coeff * adhesive_weight_share * mass_kg * gravity_mps2
      # = 0.18 * 1.0 * 21977.6 * 9.81 = 38 808.05 N (seed 002 §4.1: 38 808 N), rounded down so the
      # vehicle never caps the force the drive accounts for; change it with the vehicle section
      adhesion_force_limit_n: 38808.0
    # --- chopper (owner: plant models) ---
    chopper:
      # seed 002 Table 5 (the resistor implemented). Note: eq. 25 gives 728 V / 82.417 A = 8.83 ohm for
      # case 1 and 572 V / 104.9 A = 5.45 ohm for case 2; the table prints them the other way round
      resistance_ohm: 8.83
      # seed 002 Table 6
      peak_current_a: 100.0
      # seed 002 Table 6
      nominal_current_a: 50.0
      # assumed: the 60 s peak-current time of seed 002 Table 4, used for the chopper rating too
      peak_time_constant_s: 60.0
      # seed 002 Table 6
      max_voltage_v: 965.0
      # seed 002 §4.3 (intervention threshold at full charge)
      threshold_voltage_v: 728.0
      # assumed: ~40 kg of steel grid resistor (~500 J/(kg K)); with 0.01 K/W the 14.4 kW nominal power
      # of Table 5 settles 144 K above ambient with a 200 s time constant
      thermal_capacity_jpk: 20000.0
      thermal_resistance_kpw: 0.01
      # assumed: 25 °C
      ambient_temperature_k: 298.15
    # --- genset (owner: plant models) ---
    genset:
      # derived: seed 002 §5, 9.6 kg CO2 per hour of full use -> fuel 9.6 / 3.16 = 3.038 kg/h
      # = 8.439e-4 kg/s -> fuel power 8.439e-4 * 42.5e6 = 35.87 kW; the model's full-load efficiency
      # (eta_E = 0.368 at 7 bar, x eta_G 0.92 x AC/DC 0.96 = 0.325) gives 35.87 * 0.325 = 11.66 kW at the
      # bus (raps_plant.diesel_generator.rated_power_for_co2_rate; V_d = 1.51 l, 3 cylinders)
      rated_power_w: 11661.0
      # assumed: 1 500 rpm, 4-pole generator for 380 VAC at 50 Hz (seed 002 §2)
      engine_speed_radps: 157.08
      # assumed: full-load BMEP of a naturally aspirated small diesel
      max_bmep_pa: 700000.0
      # assumed: Willans slope e of a diesel engine (seed 000 eq. 3-33 gives no value)
      willans_e: 0.42
      # assumed: pumping loss p_LG of an unthrottled naturally aspirated diesel
      gas_exchange_loss_pa: 10000.0
      # assumed friction coefficients of seed 000 eq. 3-35 (the seed gives none): p_LF = 0.89 bar
      # at 1 500 rpm for the derived bore of 83.5 mm, typical of small diesels
      friction_k1_pa: 144000.0
      friction_k2: 0.46
      friction_k3_s2pm2: 0.00091
      friction_k4_m: 0.075
      # assumed: naturally aspirated
      boost_pressure_ratio: 1.0
      # assumed: small 3-cylinder genset engine
      cylinders: 3
      stroke_bore_ratio: 1.1
      # assumed: constant (seed 000 uses a map indexed by torque and speed that it does not print)
      generator_efficiency: 0.92
      # assumed: diode/IGBT rectifier 380 VAC -> DC bus (seed 002 §2)
      rectifier_efficiency: 0.96
      # task brief / typical diesel lower heating value
      lower_heating_value_jpkg: 42500000.0
      # derived: diesel carbon mass fraction ~0.862 x 44/12 = 3.16 kg CO2 per kg (complete combustion)
      co2_per_fuel_kgpkg: 3.16
    # --- battery (owner: battery/BMS) ---
    battery:
      model: shepherd                 # seed 002 eq. 6-13 (Li-ion, MATLAB block); "rint" = seed 000 eq. 3-37..3-41
      capacity_ah: 105.0              # seed 002 Table 4, maximum capacity Q
      nominal_voltage_v: 665.6        # seed 002 Table 4 (208 LiFePO4 cells x 3.2 V)
      max_voltage_v: 760.0            # seed 002 Table 4
      min_voltage_v: 572.0            # seed 002 Table 4
      nominal_current_a: 125.0        # seed 002 Table 4 (665.6 V x 125 A = 83 kW nominal power)
      peak_current_a: 200.0           # seed 002 Table 4, for 60 s
      peak_duration_s: 60.0           # seed 002 Table 4
      full_voltage_v: 696.0           # seed 002 §5 (Fig. 15 text): 696 V at 100 % SOC; taken at reference_current_a
      exp_voltage_v: 690.0            # calibrated: end of the short LiFePO4 exponential zone (A = 6 V, eq. 12)
      exp_capacity_ah: 3.0            # calibrated: exponential zone ~3 % of Q (B = alpha/Q_exp, eq. 13)
      nominal_capacity_ah: 86.1       # calibrated: 0.82 Q, gives the ~20 V drop 90 % -> 20 % SOC at 0.2 C (SPEC §2)
      exp_alpha: 3.0                  # derived: Tremblay 2009, exp(-3) = 5 % left at Q_exp
      reference_current_a: 21.0       # derived: 0.2 C, the MATLAB block's nominal discharge current for the fit points
      internal_resistance_ohm: 0.1585 # derived: Tremblay/MATLAB rule V_nom (1 - 0.995)/(0.2 Q) = 665.6*0.005/21
      filter_time_constant_s: 30.0    # Simulink default of the Li-ion block's current filter
      initial_soc: 0.95               # seed 000: overnight charge to 95 %
      # The real pack against the datasheet above (which is what the BMS's model knows): 0 = as the
      # datasheet. Scenarios and the estimator's consistency tests set them.
      capacity_deviation: 0.0         # assumption: real / datasheet capacity - 1
      resistance_deviation: 0.0       # assumption: real / datasheet series resistance - 1
      ocv_offset_v: 0.0               # assumption: real minus datasheet open-circuit voltage [V]
    # --- bms (owner: battery/BMS) ---
    bms:
      soc_min: 0.20                   # seed 002 §4.2: DOD 80 %, discharged from 100 to 20 %
      soc_max: 1.0                    # seed 002 eq. 11 range
      charge_voltage_limit_v: 728.0   # seed 002 §4.3 / SPEC §2: chopper threshold at 728 V bus
      peak_recovery_s: 600.0          # calibrated: assumption, 60 s peak budget refills in 10 min at <= 125 A
      limit_horizon_s: 1.0            # derived: >= the engine step, horizon of the limits before the first step
      seed: 2026                      # calibrated: any fixed seed, sensor noise is reproducible
      current_noise_std_a: 0.5        # calibrated: assumption, Hall sensor noise ~0.25 % of 200 A
      current_bias_a: 1.0             # calibrated: assumption, sensor offset 0.5 % of 200 A full scale
      voltage_noise_std_v: 0.5        # calibrated: assumption, ~0.07 % of 696 V
      # assumption: the estimator counts coulombs every step and corrects with the voltage once a second
      # (a common BMS rate; the model errors it does not carry are correlated from sample to sample)
      estimator_period_s: 1.0
      # assumption: at wake-up the BMS averages 10 s of rest readings at 10 Hz and reads the SOC off
      # its OCV curve (src/raps_bms/raps_bms/soc_estimator.py)
      rest_samples: 100
      initial_soc_error: 0.0          # none: the estimate starts from the rest voltage (set it to test convergence)
      ekf_initial_soc_std: 0.0        # no allowance beyond the sigma the OCV reading gives
      # The filter's knowledge of how far the real pack and sensors may be from the datasheet (1 sigma);
      # the estimator's consistency test draws the real pack from these:
      ekf_initial_bias_std_a: 3.0     # assumption: Hall sensor offset up to ~1.5 % of 200 A (3 sigma 9 A)
      ekf_bias_walk_std_a_per_sqrt_s: 0.001  # assumption: slow offset drift, 0.085 A in 2 h
      # assumption: 0.5 V on 208 cells = 2.4 mV a cell, the spread of a characterised LiFePO4 OCV curve
      # (its charge/discharge hysteresis, tens of mV, is not modelled by the plant either)
      ekf_initial_ocv_offset_std_v: 0.5
      ekf_ocv_offset_walk_std_v_per_sqrt_s: 0.001   # assumption: temperature drift, 0.085 V in 2 h
      ekf_initial_resistance_std_ohm: 0.03          # assumption: ~20 % of the 0.1585 ohm (ageing, temperature)
      ekf_resistance_walk_std_ohm_per_sqrt_s: 0.00001  # assumption: 0.85 mohm in 2 h
      # assumption: the polarisation term K Q/(Q - it) i* is known to ~10 % (temperature, ageing; a pack
      # 3 % off in capacity fits a K 2.5 % off)
      ekf_initial_polarisation_std: 0.1
      ekf_polarisation_walk_std_per_sqrt_s: 0.0001  # assumption: 0.85 % in 2 h
      # assumption: what the five states leave of the model error (the plant and the model share eq. 9/10)
      ekf_voltage_model_std_v: 0.2
      contactor_open_time_s: -1.0     # the pack contactor stays closed (a scenario opens it)
      # assumption: the published SOC takes the estimator's corrections beyond coulomb counting at <= 0.5 %
      # a minute (BMS practice: the level a user sees moves with the charge; raps_bms.bms, "Published SOC")
      soc_correction_rate_per_min: 0.005
    # --- loads (owner: controller) ---
    loads:
      # calibrated once to seed 002 Fig. 12 (40-min cycle at 0 permille consumes ~3 kWh), dt 0.1 s,
      # redone after the drive's energy accounting changed to the work its force does (F dx):
      #   traction alone (loads at 0, real models): 0.5674 kWh drawn - 0.1564 kWh regenerated
      #   = 0.4110 kWh net out of the pack; equipment 6 kW x 20 movements x 40 s = 1.3333 kWh;
      #   the rest is the aux base load over the 2 401.1 s run:
      #   (3.000 - 0.4110 - 1.3333) kWh x 3.6e6 J/kWh / 2401.1 s = 1 883 W
      aux_power_w: 1883.0
      # assumed: crane/platform hydraulic power pack on the bus during an equipment movement (the seed
      # gives no figure; seed 002 Fig. 11 shows power drawn while standing)
      equipment_movement_power_w: 6000.0
      # assumed: tools and sockets are on the aux base load, nothing extra during a work stop
      work_stop_power_w: 0.0
      # assumed: the hydraulics idle (unloaded) while running
      traction_equipment_power_w: 0.0
    # --- supervisor (owner: controller) ---
    supervisor:
      # seed 002 §2: 0 -> 9 km/h in 9 s
      accel_mps2: 0.27
      # assumed: railway service-brake rate (seed 002 gives none; its 60 kW braking peak at -35 permille
      # needs ~0.8 m/s2, the flat-track test "electric braking from 9 km/h to 0" gives no rate)
      decel_mps2: 0.5
      # derived: pole placement of the PI on dv/dt = T tau eta_t / (r M_eq) with 2.5 steps of Jacobi
      # dead time: 0.3 rad/s keeps 67 deg phase margin at dt = 0.1 s, 32 deg at 0.5 s (supervisor.py)
      speed_loop_bandwidth_radps: 0.3
      # derived: critically damped, no overshoot past the reference (and no regen/motoring chatter)
      speed_loop_damping: 1.0
      # derived: feed-forward of the reference acceleration and of the resistance at the gradient
      feedforward: true
      # assumed: 0.18 km/h, "stopped" for the end of a traction phase
      stop_speed_mps: 0.05
      # assumed: a stop that has not settled 30 s after the reference reached 0 moves on anyway
      stop_timeout_s: 30.0
      # assumption: a run not done 8 min later than planned (8 x the 60 s of a seed 002 run: room for a
      # genset recharge from the SOC floor) is given up at the next standstill, short of its target
      traction_timeout_s: 480.0
      # derived: holding brake at standstill, 300 Nm -> 300*41/(0.95*0.4674) = 27.7 kN > 21.5 kN needed on
      # 100 permille (M g sin(atan 0.1)), the steepest gradient a mission may give
      hold_torque_nm: 300.0
      # derived: seed 000 suggests 16 km/h for road vehicles; the APLA100-E works at <= 9 km/h, so 16 km/h
      # would forbid all regeneration: 1 km/h (0.2778 m/s) leaves the last 0.08 m of a stop to friction
      regen_min_speed_mps: 0.2778
      # seed 000 braking rule 3: regenerate while the EES is not full
      soc_full: 1.0
      # Seed 000 rules 1 and 2 start the genset below soc_high at good efficiency and below soc_low
      # always; it leaves both thresholds to its optimisation (Chapter 4). Seed 002 §2: the APLA100-E's
      # generator is for emergencies and recharging only, so the opportunistic band of rule 1 is closed
      # (soc_high = soc_low) and the genset is a recharge source below 30 % (assumption: the value of
      # seed 000's low threshold examples, ~10 kWh above the DOD limit, half a shift at +35 permille).
      soc_high: 0.3
      soc_low: 0.3
      # assumption: a recharge stops at 50 %, 14 kWh above soc_low: 85 min of the 11.7 kW genset
      genset_stop_soc: 0.5
      # assumption: a diesel should run >= 10 min per start to reach its operating temperature (short cold
      # runs wet-stack and wear it; genset controllers keep 5-15 min), and rest >= 5 min between runs
      # (starter duty): at most 1 + T / 900 s starts in T seconds, 9 in a 2 h shift
      genset_min_on_s: 600.0
      genset_min_off_s: 300.0
      # derived: seed 002 §4.2 DOD 80 % (bms.soc_min = 0.20) plus a 2 % margin for the BMS estimate's
      # error, so the supervisor withholds traction before the BMS cuts the pack (unserved power)
      soc_min: 0.22
      # assumption: withheld traction resumes 1 % above the floor (~0.7 kWh: ~4 min of genset recharge
      # net of the aux load), so the floor is not crossed back and forth every step
      soc_resume: 0.23
      # assumption: withheld for a minute with nothing that can recharge the pack (no genset, pack
      # disconnected), the mission is called off
      stranded_timeout_s: 60.0
      # seed 000 rule 1: charge from the engine only at >= 30 % engine efficiency
      genset_min_efficiency: 0.3
      # derived: genset.rated_power_w (full load is the Willans line's best efficiency, 0.368)
      genset_power_w: 11661.0
      # task brief: the chopper takes what the pack rejects
      chopper_enabled: true
    # --- duty_day (owner: analysis): what one working day is, for the battery's life cycles per day ---
    duty_day:
      # seed 002 §3: "the duty cycle of the vehicle was assumed to last 2 h per 8-h turn"
      duty_hours: 2.0
      shift_hours: 8.0
      # seed 000: 260 active work days a year (Statistics Canada), a 5-year pack life
      working_days_per_year: 260.0
      service_years: 5.0
      # seed 000: the vehicle is recharged to 95 % overnight
      overnight_charge_soc: 0.95
    # --- sim (owner: controller): step_s, seed ---
    sim:
      # derived: 0.1 s resolves the 9 s start and the 5 s stop; halving it changes the 40-min cycle's
      # consumption by < 0.5 % (tests/test_engine.py); the BMS has its own noise seed (bms.seed)
      step_s: 0.1
    # --- mission (owner: controller): the default mission of the supervisor node ---
    mission:
      # a name of src/raps_controller/config/missions/*.yaml or a mission YAML path (docs/missions.md)
      name: work_cycle_40min
      # seed 002 §5: the experimental track was flat; replaces the mission file's gradient
      # (raps run --gradient-permille)
      gradient_permille: 0.0

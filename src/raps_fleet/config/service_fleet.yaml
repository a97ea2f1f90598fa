# Fleet interface of a seed-000 service vehicle (service_van, service_truck_pto), on top of fleet.yaml
# (the same site map and chargers: a fleet shares its site). Only how tasks are driven differs: a road
# vehicle on its route, not the APLA100-E on its track at 9 km/h. ROS 2 parameter-file format (the task
# server's --params-file, after fleet.yaml: a later file wins). Every value carries its source.
/**:
  ros__parameters:
    tasks:
      # derived: the UDDS's mean speed over the cycle, 8.75 m/s (31.5 km/h; data/udds.csv), the service
      # vehicle's own driving in seed 000's day
      default_speed_mps: 8.75
      # derived: the UDDS's top speed, 25.35 m/s (raps_service.route_drive.LiveDriveParams.max_speed_mps)
      max_speed_mps: 25.35

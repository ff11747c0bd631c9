# Domain randomization of the simulator (issue 3 item 6). Every episode (SimControl.Reset with
# preset CONFIG) draws its values from these ranges with the episode's seed. Units: K, m, s, rad.
lights_min: 2                    # point lights around the cell
lights_max: 4
light_temperature_min_k: 3500    # warm halogen ... daylight
light_temperature_max_k: 6500
light_intensity_min: 0.6
light_intensity_max: 1.4
oil_stains: true                 # Perlin-noise oil stains and dark spots on parts
stain_coverage_min: 0.15
stain_coverage_max: 0.45
depth_hole_scale: 1.0            # 1 = the sensor model's configured hole rates
floor_unevenness: 0.02           # ±2 cm
walk_stop_error_min: 0.02        # the walking base stops 2-3 cm off
walk_stop_error_max: 0.03
walk_yaw_error_max: 0.01
vibration_amplitude: 0.0015      # ±1.5 mm arm vibration after a walk
vibration_frequency_hz: 4.0
vibration_decay_s: 0.8
warm_damping_increase: 0.15      # joints 15 % more damped hot than cold
initial_joint_temperature_degc: 22.0
camera_error_scale: 1.0          # true camera vs nominal: the errors below × this scale
camera_focal_error: 0.006
camera_center_error_px: 2.0
camera_k1: -0.02
camera_mount_error_m: 0.0015
camera_mount_error_rad: 0.004

# The machine-tending cell: every solid of the workstation and the named things the cycle needs.
# Loaded by the simulator, motion planning and grasp planning (services/common/model/
# cell_description.h), so the planner's world holds every solid the simulator has.
#
# Format
#   name: <cell name>
#   materials: {<name>: {albedo: [r, g, b] linear in [0, 1], specular: [0, 1],
#                        shininess: Phong exponent, friction: Coulomb, restitution: [0, 1]}}
#   solids:            # rigid bodies; static except the door (moved by the simulator)
#     - name: unique            category: table|bin|cnc|door|fixture|pin|nozzle|button|conveyor|
#       pose: X_W_solid                   fence|fence_post|floor|marker
#       material: <name under materials> or an inline material map
#       shapes:        # in the solid's frame
#         - {type: box, size: [x, y, z] full extents, pose: X_solid_shape}
#         - {type: cylinder, radius: r, length: l (along local z), pose: ...}
#         - {type: sphere, radius: r, pose: ...}
#         - {type: mesh, file: path relative to this file, scale: [sx, sy, sz], pose: ...}
#   stations: [{name, pose: X_W_base}]   where the walking base stands (base_link on the floor)
#   bin: {solid, pose: X_W_bin (inner floor centre, z up), inner_size: [length x, width y,
#         wall height], wall_thickness}
#   fixture: {solid, pose: X_W_fixture (plate top centre, x through the two pins, z up),
#             seat_tolerance_m, seat_tolerance_rad}    a part P is seated at X_W_fixture·X_fixture_P
#   door: {solid (pose = closed), open_direction: unit vector in W, travel: m, speed: m/s}
#   conveyor: {solid, pose: X_W_belt (belt surface centre, parts travel along +x), length,
#              width, speed}
#   button: {solid, pose: X_W_button (press surface, z out)}
#   light_curtain: {p_a, p_b: feet of the two columns in W, height}
#   fiducials: [{id, family: tag36h11, size: black square edge m, pose: X_W_tag (tag centre,
#               z out of the face, x to the right of the tag image read from the front, y up
#               in it: the image's down is -y)}]
# Poses are {xyz: [m], rpy: [rad]} with R = Rz(yaw)·Ry(pitch)·Rx(roll) (URDF). Unknown keys
# and bad values are load errors naming the key path.
#
# Layout (W: floor, z up, origin at a corner outside the fence; all numbers in metres)
#   bin station base (1.60, 1.30), cnc station base (1.60, 2.50): both face +x, 1.20 apart; the
#     base walks along x = 1.60.
#   loading table x 1.80..2.50, y 0.75..1.65, top 1.10; its front edge is 0.20 in front of the
#     bin station. Bin inner floor centre (2.03, 1.20, 1.104), inner 0.40 x 0.60 x 0.20, rim at
#     1.304; the dent is on the far wall (+x).
#   CNC housing x 1.88..3.28, y 1.70..3.30, 2.2 tall; door opening in the front panel
#     y 2.00..2.60, z 0.90..1.60; the door slides +y by 0.64. Fixture plate top centre
#     (2.10, 2.30, 1.00), pins along y at 2.225 and 2.375 (0.50 in front of and 0.20 right of
#     the cnc station); coolant nozzle 85 mm behind the pin line. Cycle-start button on the
#     machine front at (1.82, 1.88, 1.25).
#   outfeed conveyor belt x 0.30..1.80, y 2.77..3.07, top 0.85 (left of the cnc station),
#     carrying parts along -x out through the fence.
#   fence x 0.90..3.60, y 0.30..3.60 with 14 posts (fence_post_1..14; the west posts are within
#     the arm's reach when the waist turns back); the opening y = 0.30, x 1.70..2.70 is guarded
#     by the light curtain (operator access to the loading table).
#   fiducials (tag36h11, 40 mm): 0, 1 on the table beside the bin; 2, 3, 4 on the fixture
#     plate; 5 on the machine front beside the door opening.

name: machine_tending_cell

materials:
  floor_concrete: {albedo: [0.42, 0.42, 0.4], specular: 0.02, shininess: 10, friction: 0.8, restitution: 0.05}
  table_steel_painted: {albedo: [0.2, 0.32, 0.45], specular: 0.1, shininess: 30, friction: 0.5, restitution: 0.05}
  bin_steel: {albedo: [0.5, 0.51, 0.53], specular: 0.35, shininess: 80, friction: 0.45, restitution: 0.05}
  cnc_housing: {albedo: [0.78, 0.79, 0.8], specular: 0.12, shininess: 40, friction: 0.5, restitution: 0.05}
  cnc_window_frame: {albedo: [0.25, 0.26, 0.28], specular: 0.15, shininess: 40, friction: 0.5, restitution: 0.05}
  cnc_interior: {albedo: [0.35, 0.36, 0.38], specular: 0.3, shininess: 60, friction: 0.4, restitution: 0.05}
  fixture_steel: {albedo: [0.55, 0.56, 0.58], specular: 0.45, shininess: 120, friction: 0.35, restitution: 0.02}
  pin_hardened: {albedo: [0.65, 0.66, 0.68], specular: 0.6, shininess: 200, friction: 0.25, restitution: 0.02}
  nozzle_plastic: {albedo: [0.85, 0.45, 0.1], specular: 0.2, shininess: 40, friction: 0.5, restitution: 0.05}
  button_green: {albedo: [0.1, 0.7, 0.15], specular: 0.25, shininess: 50, friction: 0.8, restitution: 0.05}
  button_housing: {albedo: [0.12, 0.12, 0.13], specular: 0.1, shininess: 30, friction: 0.6, restitution: 0.05}
  conveyor_belt: {albedo: [0.06, 0.06, 0.07], specular: 0.05, shininess: 10, friction: 0.9, restitution: 0.02}
  conveyor_frame: {albedo: [0.6, 0.61, 0.63], specular: 0.25, shininess: 60, friction: 0.5, restitution: 0.05}
  fence_yellow: {albedo: [0.85, 0.7, 0.08], specular: 0.15, shininess: 30, friction: 0.5, restitution: 0.05}
  fence_mesh: {albedo: [0.18, 0.18, 0.19], specular: 0.1, shininess: 20, friction: 0.5, restitution: 0.05}
  curtain_column: {albedo: [0.8, 0.6, 0.05], specular: 0.2, shininess: 40, friction: 0.5, restitution: 0.05}
  marker_white: {albedo: [0.9, 0.9, 0.9], specular: 0.02, shininess: 10, friction: 0.6, restitution: 0.05}

solids:
  # top face at z = 0
  - name: floor
    category: floor
    pose: {xyz: [2.25, 1.95, -0.025]}
    material: floor_concrete
    shapes:
      - {type: box, size: [4, 4, 0.05]}
  # frame on the top surface centre; front edge 0.20 m in front of the bin station
  - name: loading_table
    category: table
    pose: {xyz: [2.15, 1.2, 1.1]}
    material: table_steel_painted
    shapes:
      - {type: box, size: [0.7, 0.9, 0.04], pose: {xyz: [0, 0, -0.02]}}
      - {type: box, size: [0.05, 0.05, 1.06], pose: {xyz: [-0.3, -0.4, -0.57]}}
      - {type: box, size: [0.05, 0.05, 1.06], pose: {xyz: [-0.3, 0.4, -0.57]}}
      - {type: box, size: [0.05, 0.05, 1.06], pose: {xyz: [0.3, -0.4, -0.57]}}
      - {type: box, size: [0.05, 0.05, 1.06], pose: {xyz: [0.3, 0.4, -0.57]}}
  # frame at the inner floor centre; walls 4 mm; the far wall (+x) is dented between y = 0.02 and
  # 0.16: that segment is 15 mm lower and leans 8 deg inward
  - name: bin
    category: bin
    pose: {xyz: [2.03, 1.2, 1.104]}
    material: bin_steel
    shapes:
      - {type: box, size: [0.408, 0.608, 0.004], pose: {xyz: [0, 0, -0.002]}}
      - {type: box, size: [0.004, 0.608, 0.2], pose: {xyz: [-0.202, 0, 0.1]}}
      - {type: box, size: [0.4, 0.004, 0.2], pose: {xyz: [0, -0.302, 0.1]}}
      - {type: box, size: [0.4, 0.004, 0.2], pose: {xyz: [0, 0.302, 0.1]}}
      - {type: box, size: [0.004, 0.324, 0.2], pose: {xyz: [0.202, -0.142, 0.1]}}
      - {type: box, size: [0.004, 0.144, 0.2], pose: {xyz: [0.202, 0.232, 0.1]}}
      - {type: box, size: [0.004, 0.14, 0.185], pose: {xyz: [0.189092262, 0.09, 0.0915949796], rpy: [0, -0.14, 0]}}
  # machining centre enclosure; door opening y 2.00..2.60, z 0.90..1.60 in the front panel
  - name: cnc_housing
    category: cnc
    pose: {xyz: [2.58, 2.5, 0]}
    material: cnc_housing
    shapes:
      - {type: box, size: [0.03, 1.6, 2.2], pose: {xyz: [0.685, 0, 1.1]}}
      - {type: box, size: [1.4, 0.03, 2.2], pose: {xyz: [0, -0.785, 1.1]}}
      - {type: box, size: [1.4, 0.03, 2.2], pose: {xyz: [0, 0.785, 1.1]}}
      - {type: box, size: [1.4, 1.6, 0.03], pose: {xyz: [0, 0, 2.185]}}
      - {type: box, size: [1.4, 1.6, 0.1], pose: {xyz: [0, 0, 0.05]}}
      - {type: box, size: [0.03, 0.3, 2.2], pose: {xyz: [-0.685, -0.65, 1.1]}}
      - {type: box, size: [0.03, 0.7, 2.2], pose: {xyz: [-0.685, 0.45, 1.1]}}
      - {type: box, size: [0.03, 0.6, 0.9], pose: {xyz: [-0.685, -0.2, 0.45]}}
      - {type: box, size: [0.03, 0.6, 0.6], pose: {xyz: [-0.685, -0.2, 1.9]}}
  # machine table; top at 0.95 m
  - name: cnc_table
    category: cnc
    pose: {xyz: [2.27, 2.3, 0.1]}
    material: cnc_interior
    shapes:
      - {type: box, size: [0.66, 1, 0.85], pose: {xyz: [0, 0, 0.425]}}
  # spindle head parked above the fixture (tool tip at 1.65 m)
  - name: cnc_spindle
    category: cnc
    pose: {xyz: [2.2, 2.3, 1.8]}
    material: cnc_interior
    shapes:
      - {type: box, size: [0.3, 0.3, 0.35], pose: {xyz: [0, 0, 0.175]}}
      - {type: cylinder, radius: 0.05, length: 0.15, pose: {xyz: [0, 0, -0.075]}}
  # pose when closed; overlaps the opening by 30 mm each side; a handle on the robot side
  - name: cnc_door
    category: door
    pose: {xyz: [1.865, 2.3, 1.25]}
    material: cnc_window_frame
    shapes:
      - {type: box, size: [0.02, 0.66, 0.76]}
      - {type: box, size: [0.04, 0.03, 0.2], pose: {xyz: [-0.03, -0.25, 0]}}
  # fixture frame: plate top centre, x through both pins, z up
  - name: fixture_plate
    category: fixture
    pose: {xyz: [2.1, 2.3, 1], rpy: [0, 0, 1.57079633]}
    material: fixture_steel
    shapes:
      - {type: box, size: [0.36, 0.16, 0.025], pose: {xyz: [0, 0, -0.0125]}}
      - {type: box, size: [0.3, 0.1, 0.025], pose: {xyz: [0, 0, -0.0375]}}
  # locating pin, diameter 12.5 mm, 26 mm above the plate
  - name: fixture_pin_1
    category: pin
    pose: {xyz: [2.1, 2.225, 1.013], rpy: [0, 0, 1.57079633]}
    material: pin_hardened
    shapes:
      - {type: cylinder, radius: 0.00625, length: 0.026}
  # locating pin, diameter 12.5 mm, 26 mm above the plate
  - name: fixture_pin_2
    category: pin
    pose: {xyz: [2.1, 2.375, 1.013], rpy: [0, 0, 1.57079633]}
    material: pin_hardened
    shapes:
      - {type: cylinder, radius: 0.00625, length: 0.026}
  # coolant nozzle, tip 85 mm from the pin line, 50 mm above the plate (tight next to the part)
  - name: coolant_nozzle
    category: nozzle
    pose: {xyz: [2.24156854, 2.3, 1.10656854], rpy: [0.785398163, 0, 1.57079633]}
    material: nozzle_plastic
    shapes:
      - {type: cylinder, radius: 0.007, length: 0.16}
  # frame on the press surface, z out of the machine (-x)
  - name: cycle_start_button
    category: button
    pose: {xyz: [1.82, 1.88, 1.25], rpy: [0, -1.57079633, 0]}
    material: button_green
    shapes:
      - {type: cylinder, radius: 0.02, length: 0.02, pose: {xyz: [0, 0, -0.01]}}
  # control box the button sits on
  - name: button_box
    category: cnc
    pose: {xyz: [1.86, 1.88, 1.25]}
    material: button_housing
    shapes:
      - {type: box, size: [0.04, 0.12, 0.16]}
  # belt surface centre; parts travel along -x, out through the fence
  - name: conveyor_belt
    category: conveyor
    pose: {xyz: [1.05, 2.92, 0.85]}
    material: conveyor_belt
    shapes:
      - {type: box, size: [1.5, 0.3, 0.02], pose: {xyz: [0, 0, -0.01]}}
  # side rails (25 mm above the belt) and legs
  - name: conveyor_frame
    category: conveyor
    pose: {xyz: [1.05, 2.92, 0]}
    material: conveyor_frame
    shapes:
      - {type: box, size: [1.5, 0.04, 0.075], pose: {xyz: [0, 0.17, 0.8375]}}
      - {type: box, size: [1.5, 0.04, 0.075], pose: {xyz: [0, -0.17, 0.8375]}}
      - {type: box, size: [0.05, 0.38, 0.8], pose: {xyz: [-0.7, 0, 0.4]}}
      - {type: box, size: [0.05, 0.38, 0.8], pose: {xyz: [0.7, 0, 0.4]}}
  - name: fence_post_1
    category: fence_post
    pose: {xyz: [0.9, 0.3, 0]}
    material: fence_yellow
    shapes:
      - {type: box, size: [0.06, 0.06, 2], pose: {xyz: [0, 0, 1]}}
  # carries a light-curtain column
  - name: fence_post_2
    category: fence_post
    pose: {xyz: [1.7, 0.3, 0]}
    material: curtain_column
    shapes:
      - {type: box, size: [0.06, 0.06, 2], pose: {xyz: [0, 0, 1]}}
  # carries a light-curtain column
  - name: fence_post_3
    category: fence_post
    pose: {xyz: [2.7, 0.3, 0]}
    material: curtain_column
    shapes:
      - {type: box, size: [0.06, 0.06, 2], pose: {xyz: [0, 0, 1]}}
  - name: fence_post_4
    category: fence_post
    pose: {xyz: [3.6, 0.3, 0]}
    material: fence_yellow
    shapes:
      - {type: box, size: [0.06, 0.06, 2], pose: {xyz: [0, 0, 1]}}
  - name: fence_post_5
    category: fence_post
    pose: {xyz: [3.6, 1.4, 0]}
    material: fence_yellow
    shapes:
      - {type: box, size: [0.06, 0.06, 2], pose: {xyz: [0, 0, 1]}}
  - name: fence_post_6
    category: fence_post
    pose: {xyz: [3.6, 2.5, 0]}
    material: fence_yellow
    shapes:
      - {type: box, size: [0.06, 0.06, 2], pose: {xyz: [0, 0, 1]}}
  - name: fence_post_7
    category: fence_post
    pose: {xyz: [3.6, 3.6, 0]}
    material: fence_yellow
    shapes:
      - {type: box, size: [0.06, 0.06, 2], pose: {xyz: [0, 0, 1]}}
  - name: fence_post_8
    category: fence_post
    pose: {xyz: [2.7, 3.6, 0]}
    material: fence_yellow
    shapes:
      - {type: box, size: [0.06, 0.06, 2], pose: {xyz: [0, 0, 1]}}
  - name: fence_post_9
    category: fence_post
    pose: {xyz: [1.8, 3.6, 0]}
    material: fence_yellow
    shapes:
      - {type: box, size: [0.06, 0.06, 2], pose: {xyz: [0, 0, 1]}}
  - name: fence_post_10
    category: fence_post
    pose: {xyz: [0.9, 3.6, 0]}
    material: fence_yellow
    shapes:
      - {type: box, size: [0.06, 0.06, 2], pose: {xyz: [0, 0, 1]}}
  - name: fence_post_11
    category: fence_post
    pose: {xyz: [0.9, 3.15, 0]}
    material: fence_yellow
    shapes:
      - {type: box, size: [0.06, 0.06, 2], pose: {xyz: [0, 0, 1]}}
  - name: fence_post_12
    category: fence_post
    pose: {xyz: [0.9, 2.7, 0]}
    material: fence_yellow
    shapes:
      - {type: box, size: [0.06, 0.06, 2], pose: {xyz: [0, 0, 1]}}
  - name: fence_post_13
    category: fence_post
    pose: {xyz: [0.9, 1.9, 0]}
    material: fence_yellow
    shapes:
      - {type: box, size: [0.06, 0.06, 2], pose: {xyz: [0, 0, 1]}}
  - name: fence_post_14
    category: fence_post
    pose: {xyz: [0.9, 1.1, 0]}
    material: fence_yellow
    shapes:
      - {type: box, size: [0.06, 0.06, 2], pose: {xyz: [0, 0, 1]}}
  - name: fence_panel_1
    category: fence
    pose: {xyz: [1.3, 0.3, 0]}
    material: fence_mesh
    shapes:
      - {type: box, size: [0.74, 0.02, 1.85], pose: {xyz: [0, 0, 1.075]}}
  - name: fence_panel_2
    category: fence
    pose: {xyz: [3.15, 0.3, 0]}
    material: fence_mesh
    shapes:
      - {type: box, size: [0.84, 0.02, 1.85], pose: {xyz: [0, 0, 1.075]}}
  - name: fence_panel_3
    category: fence
    pose: {xyz: [3.6, 0.85, 0]}
    material: fence_mesh
    shapes:
      - {type: box, size: [0.02, 1.04, 1.85], pose: {xyz: [0, 0, 1.075]}}
  - name: fence_panel_4
    category: fence
    pose: {xyz: [3.6, 1.95, 0]}
    material: fence_mesh
    shapes:
      - {type: box, size: [0.02, 1.04, 1.85], pose: {xyz: [0, 0, 1.075]}}
  - name: fence_panel_5
    category: fence
    pose: {xyz: [3.6, 3.05, 0]}
    material: fence_mesh
    shapes:
      - {type: box, size: [0.02, 1.04, 1.85], pose: {xyz: [0, 0, 1.075]}}
  - name: fence_panel_6
    category: fence
    pose: {xyz: [3.15, 3.6, 0]}
    material: fence_mesh
    shapes:
      - {type: box, size: [0.84, 0.02, 1.85], pose: {xyz: [0, 0, 1.075]}}
  - name: fence_panel_7
    category: fence
    pose: {xyz: [2.25, 3.6, 0]}
    material: fence_mesh
    shapes:
      - {type: box, size: [0.84, 0.02, 1.85], pose: {xyz: [0, 0, 1.075]}}
  - name: fence_panel_8
    category: fence
    pose: {xyz: [1.35, 3.6, 0]}
    material: fence_mesh
    shapes:
      - {type: box, size: [0.84, 0.02, 1.85], pose: {xyz: [0, 0, 1.075]}}
  - name: fence_panel_9
    category: fence
    pose: {xyz: [0.9, 3.375, 0]}
    material: fence_mesh
    shapes:
      - {type: box, size: [0.02, 0.39, 1.85], pose: {xyz: [0, 0, 1.075]}}
  - name: fence_panel_10
    category: fence
    pose: {xyz: [0.9, 2.925, 0]}
    material: fence_mesh
    shapes:
      - {type: box, size: [0.02, 0.39, 0.9], pose: {xyz: [0, 0, 1.55]}}
  - name: fence_panel_11
    category: fence
    pose: {xyz: [0.9, 2.3, 0]}
    material: fence_mesh
    shapes:
      - {type: box, size: [0.02, 0.74, 1.85], pose: {xyz: [0, 0, 1.075]}}
  - name: fence_panel_12
    category: fence
    pose: {xyz: [0.9, 1.5, 0]}
    material: fence_mesh
    shapes:
      - {type: box, size: [0.02, 0.74, 1.85], pose: {xyz: [0, 0, 1.075]}}
  - name: fence_panel_13
    category: fence
    pose: {xyz: [0.9, 0.7, 0]}
    material: fence_mesh
    shapes:
      - {type: box, size: [0.02, 0.74, 1.85], pose: {xyz: [0, 0, 1.075]}}
  # white plate carrying AprilTag 0 (tag36h11, 40 mm), top face = the tag
  - name: tag_0
    category: marker
    pose: {xyz: [2.03, 0.83, 1.101]}
    material: marker_white
    shapes:
      - {type: box, size: [0.056, 0.056, 0.001], pose: {xyz: [0, 0, -0.0005]}}
  - name: tag_1
    category: marker
    pose: {xyz: [2.03, 1.575, 1.101]}
    material: marker_white
    shapes:
      - {type: box, size: [0.056, 0.056, 0.001], pose: {xyz: [0, 0, -0.0005]}}
  - name: tag_2
    category: marker
    pose: {xyz: [2.06, 2.445, 1.001], rpy: [0, 0, 1.57079633]}
    material: marker_white
    shapes:
      - {type: box, size: [0.056, 0.056, 0.001], pose: {xyz: [0, 0, -0.0005]}}
  - name: tag_3
    category: marker
    pose: {xyz: [2.06, 2.155, 1.001], rpy: [0, 0, 1.57079633]}
    material: marker_white
    shapes:
      - {type: box, size: [0.056, 0.056, 0.001], pose: {xyz: [0, 0, -0.0005]}}
  - name: tag_4
    category: marker
    pose: {xyz: [2.14, 2.445, 1.001], rpy: [0, 0, 1.57079633]}
    material: marker_white
    shapes:
      - {type: box, size: [0.056, 0.056, 0.001], pose: {xyz: [0, 0, -0.0005]}}
  - name: tag_5
    category: marker
    pose: {xyz: [1.879, 1.92, 1.45], rpy: [0, -1.57079633, 0]}
    material: marker_white
    shapes:
      - {type: box, size: [0.056, 0.056, 0.001], pose: {xyz: [0, 0, -0.0005]}}

stations:
  - {name: bin, pose: {xyz: [1.6, 1.3, 0]}}   # facing the loading table (+x)
  - {name: cnc, pose: {xyz: [1.6, 2.5, 0]}}   # facing the machine door (+x), 1.2 m from bin

bin: {solid: bin, pose: {xyz: [2.03, 1.2, 1.104]}, inner_size: [0.4, 0.6, 0.2], wall_thickness: 0.004}
fixture: {solid: fixture_plate, pose: {xyz: [2.1, 2.3, 1], rpy: [0, 0, 1.57079633]}, seat_tolerance_m: 0.0005,
          seat_tolerance_rad: 0.01}
door: {solid: cnc_door, open_direction: [0, 1, 0], travel: 0.64, speed: 0.3}
conveyor: {solid: conveyor_belt, pose: {xyz: [1.05, 2.92, 0.85], rpy: [0, 0, 3.14159265]}, length: 1.5, width: 0.3,
           speed: 0.15}
button: {solid: cycle_start_button, pose: {xyz: [1.82, 1.88, 1.25], rpy: [0, -1.57079633, 0]}}
light_curtain: {p_a: [1.7, 0.3, 0], p_b: [2.7, 0.3, 0], height: 1.8}

fiducials:
  - {id: 0, family: tag36h11, size: 0.04, pose: {xyz: [2.03, 0.83, 1.101]}}   # table, right of the bin
  - {id: 1, family: tag36h11, size: 0.04, pose: {xyz: [2.03, 1.575, 1.101]}}   # table, left of the bin
  - {id: 2, family: tag36h11, size: 0.04, pose: {xyz: [2.06, 2.445, 1.001], rpy: [0, 0, 1.57079633]}}   # fixture plate
  - {id: 3, family: tag36h11, size: 0.04, pose: {xyz: [2.06, 2.155, 1.001], rpy: [0, 0, 1.57079633]}}   # fixture plate
  - {id: 4, family: tag36h11, size: 0.04, pose: {xyz: [2.14, 2.445, 1.001], rpy: [0, 0, 1.57079633]}}   # fixture plate
  - {id: 5, family: tag36h11, size: 0.04, pose: {xyz: [1.879, 1.92, 1.45], rpy: [0, -1.57079633, 0]}}   # machine front, right of the door opening, facing -x

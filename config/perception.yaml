# cell-perception configuration. Every key can be overridden by a CELL_<KEY> environment variable
# or a --<key> flag (see `cell-perception --help`); an unknown key stops the service (exit code 2).
grpc_address: 127.0.0.1:50052
metrics_address: 127.0.0.1:9102
log_level: info
log_format: text
shutdown_deadline_s: 5

# Models (relative paths resolve against this file's folder).
parts_dir: ../sim/assets/parts   # the cell's part types, built in the background after SERVING
preload_parts: ""                # comma-separated subset of parts_dir; empty = all
cell: ../sim/assets/cell/cell.yaml   # fixture, stations, fiducials for LocateFixture/Station
model_cache_dir: ""              # empty = $XDG_CACHE_HOME/cell-perception or /tmp/cell-perception-cache
model_cache: true                # reuse built models keyed by mesh content + parameters
model_sampling_rel: 0.04         # model sampling distance / diameter
model_angle_bins: 30             # PPF angle quantization
default_estimator: ppf           # ppf (patented, MVTec) | fpfh_ransac (patent-free)

# Input limits and segmentation.
max_frame_pixels: 12582912       # 4096 x 3072
segmenter: geometric             # geometric | dnn
dnn_model_path: ""               # ONNX model, required with segmenter: dnn
dnn_threshold: 0.5

# Detection defaults (a request's 0 means these) and rejection thresholds.
max_instances: 20
min_score: 0.5                   # fit score below: LOW_SCORE
min_visibility: 0.6              # visible fraction below: OCCLUDED
max_covered: 0.12                # hidden by parts above it: COVERED
max_free_space_violation: 0.1
max_position_stddev: 0.002       # m
max_rotation_stddev: 0.02        # rad
max_out_of_view: 1.0             # model fraction beyond the image border (less the margin) above
                                 # which a part is OUT_OF_VIEW; 1 = never (see README)
view_margin_px: 8                # px kept clear along the image border
voxel: 0.0                       # m, voting sampling; 0 = the models' sampling
refine_voxel: 0.003              # m, ICP sampling
scene_cloud_voxel: 0.003         # m, returned scene cloud
fit_tolerance: 0.003             # m
hypotheses_per_segment: 6
max_refined: 8                   # candidate places refined by ICP per frame
min_segment_points: 40
max_segments: 40
threads: 2                       # the cell PC has two cores
weight_on_top: 0.35              # pickability weights
weight_visibility: 0.25
weight_score: 0.3
weight_grasp_side: 0.1

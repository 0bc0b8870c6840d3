# Parameters of the pndmp nodes, with their defaults (the nodes declare exactly these;
# test/ros_logic/test_ros_parameters.py holds this file to pndmp_ros/parameters.py).
# Pass another file with:  ros2 launch pndmp sim.launch.py params_file:=/path/to.yaml
# Keys match the node in any namespace (/**/<node>).

/**/trajectory_server:
  ros__parameters:
    # lambda at request time (docs/method.md, section 6): how strongly plans avoid the negatives; applied through the lambda path, no retraining; changeable at run time [dimensionless]
    negative_weight: 0.5
    # plan duration; 0 means the model's (mean of its positives) [s]
    duration: 0.0
    # poses per plan; 0 means the model's [poses]
    n_points: 0
    # frame of every path and pose
    frame_id: "world"
    # model file loaded at start if present (the collector saves here) [path]
    model_path: "~/.ros/pndmp/model.json"
    # guarded: the DAgger loop's guard per request (the smallest lambda that clears the stored contacts near the plan, within the shape bound; lambda = 0 where none is near); fixed: every plan at negative_weight
    plan_mode: "guarded"
    # guarded: stored contacts farther than this from a request's lambda = 0 plan are ignored [m]
    constraint_radius: 0.05

/**/demo_collector:
  ros__parameters:
    # folder of the demonstration store (pndmp.db, SQLite WAL) [path]
    data_dir: "~/.ros/pndmp"
    # where the trained model is saved; empty means data_dir/model.json [path]
    model_path: ""
    # frame of every path and pose
    frame_id: "world"
    # paths with more poses are refused [poses]
    max_poses: 10000
    # retrain in the background after every new negative [bool]
    retrain_on_negative: false
    # Gaussian components of a freshly fitted model [components]
    n_components: 4
    # lambda used in training (top of the lambda path) [dimensionless]
    train_negative_weight: 0.5
    # seed of the k-means++ initialisation [seed]
    random_seed: 0
    # informative negative: displacement into the obstacle as a fraction of the contact depth [fraction]
    negative_push: 0.5
    # informative negative: half-width of the smooth window around a contact [samples]
    negative_window: 30
    # how a failed rollout becomes a training negative: target (the converging loop of docs/method.md, section 7; the default) or informative (the rollout pushed into the obstacle)
    negative_mode: "target"
    # target loop: displacement as a fraction of the clearance deficit (integral update) [fraction]
    target_push: 1.2
    # target loop: integral gain of the target per failure region [dimensionless]
    target_gain: 0.6
    # target loop: half-width of a failure window around the contacts [samples]
    target_window: 30
    # target loop: ramp of the force-domain bump [samples]
    target_ramp: 15
    # target loop: target negatives as a force bump's response (force) or as p0 - G / c (position)
    target_domain: "force"
    # target loop: a region's away direction fixed at its first failure (fixed) or each failure's own (per_failure)
    target_direction: "fixed"
    # target loop: a contact says which side the obstacle is on when its unit normal's part across the path is at least this long; a region without such contacts is blind and sweeps both sides (0: every contact says it) [fraction]
    target_side_across: 0.5
    # target loop: least clearance deficit of a failure, as a fraction of the demonstrations' spread [fraction]
    target_deficit_floor: 0.05
    # target loop: clearance the negatives aim for beyond the reported deficit (a rollout's deficit is its deepest contact plus this) [m]
    target_margin: 0.003
    # target loop: choose the next query lambda by the shape guard's line search [bool]
    target_guard: true
    # target loop: shape bound: RMSE to the lambda = 0 plan outside the failure windows, as a fraction of the demonstrations' spread [fraction]
    target_shape_bound_fraction: 0.5
    # target loop: half-width around the failure regions left out of the shape bound; 0 means the ramp (force domain) or the window (position domain) [samples]
    target_shape_window: 60
    # target loop: a stored contact's need: its scaled depth times this [dimensionless]
    target_need_factor: 1.0
    # target loop: lambdas the guard searches: the whole grid (grid) or up to the trained top (trained)
    target_search_range: "grid"
    # target loop: candidate query lambdas, increasing [dimensionless]
    target_lambda_grid: [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.1, 0.11, 0.12, 0.13, 0.14, 0.15, 0.16, 0.17, 0.18, 0.19, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.2, 1.25, 1.3, 1.35, 1.4, 1.45, 1.5, 1.55, 1.6, 1.65, 1.7, 1.75, 1.8, 1.85, 1.9, 1.95, 2.0]
    # target loop: clearance before shape: the widest shape bound is the bound times bound_growth to this power (0: a fixed bound) [widenings]
    target_max_widenings: 4
    # target loop: factor of one widening of the shape bound [factor]
    target_bound_growth: 2.0
    # target loop: when the shape bound widens: whenever no lambda within it meets the stored contacts (clearance) or only instead of falling back to lambda = 0 (fallback, the rule of before)
    target_widening: "clearance"
    # target loop: the model's trust region during the loop's refits; none when 0 (ROS) or None [lambda = 0 standard deviations]
    target_trust_region: 0.0
    # a mark_negative with no unmarked rollout waits this long for the next rollout [s]
    mark_timeout: 5.0
    # demonstrations that move less (largest per-axis range) are refused [m]
    min_extent: 0.001
    # demonstrations that move less than this fraction of the stored positives' median start-goal distance are refused [fraction]
    min_relative_extent: 0.05
    # record_demonstration: base link of the kinematic chain (the frame of the stored path, frame_id)
    base_frame: "panda_link0"
    # record_demonstration: the link whose poses are recorded
    tip_frame: "panda_grasptarget"
    # record_demonstration: the chain's joints, separated by spaces or commas; empty means the URDF chain's
    joint_names: ""
    # record_demonstration: URDF file of the arm; empty means the robot_description topic [path]
    urdf_file: ""

/**/sim_bridge:
  ros__parameters:
    # frame of every path and pose
    frame_id: "world"
    # frame of the camera images
    camera_frame: "camera_optical_frame"
    # rate of camera frames [Hz]
    camera_rate: 2.0
    # rate of joint_states, and of the steps of a joint trajectory being played [Hz]
    joint_state_rate: 50.0
    # publish mark_negative when a rollout collides (closes the DAgger loop) [bool]
    auto_mark_collisions: false
    # playback: kinematic (IK, exact contacts) or physics (position control at 240 Hz)
    mode: "kinematic"
    # scene seed (bottle placement) [seed]
    seed: 0
    # grid cell 0-8 of the bottle; -1 means the seed's [cell]
    bottle_cell: -1
    # paths with more poses are refused [poses]
    max_poses: 10000
    # play execute Paths (Cartesian, by PyBullet's IK); false when an arm_executor sends joint trajectories [bool]
    execute_paths: true
    # unmodelled static boxes, 'hx hy hz x y z' per box (half extents, centre in the world
    # frame), boxes separated by ';'; empty means none; changeable at run time [m]
    obstacles: ""

/**/arm_executor:
  ros__parameters:
    # frame of every path and pose
    frame_id: "world"
    # base link of the kinematic chain: the frame of execute paths and rollouts (frame_id)
    base_frame: "panda_link0"
    # link whose pose the plans give (the grasp target of the Panda's hand)
    tip_frame: "panda_grasptarget"
    # the controller's joints, separated by spaces or commas; empty means the URDF chain's joints from the base
    joint_names: ""
    # URDF file of the arm; empty means the robot_description topic [path]
    urdf_file: ""
    # the rollout keeps recording joint_states this long after the trajectory's end [s]
    settle_time: 0.5
    # how often the end of a rollout is checked [Hz]
    rollout_check_rate: 20.0
    # paths with more poses are refused [poses]
    max_poses: 10000

/**/bottle_detector:
  ros__parameters:
    # frame of bottle_pose
    world_frame: "world"
    # world_from_camera of the camera optical frame, 16 values row-major (the simulated overhead camera by default) [m]
    camera_pose: [0.0, -1.0, 0.0, 0.55, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.85, 0.0, 0.0, 0.0, 1.0]
    # largest stamp difference of a paired image and depth frame [s]
    max_skew: 0.02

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
    # target loop: displacement as a fraction of the deepest contact's depth [fraction]
    target_push: 1.2
    # target loop: integral gain of the target per failure region [dimensionless]
    target_gain: 0.6
    # target loop: ramp of the force-domain bump [samples]
    target_ramp: 60
    # target loop: clearance the negatives aim for beyond the contacts' penetration [m]
    target_margin: 0.003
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

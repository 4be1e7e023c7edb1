# Asterisk scenario: the ROS 2 nodes (ros2 launch inverse_dynamics_learner asterisk.launch.py)
# and the ROS-free runner (invdyn run --config config/asterisk.yaml) read this same file.
# Every parameter is listed with its default; 'invdyn config --describe' explains each one.
puma_sim:
  ros__parameters:
    joint_names: ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6"]  # joint names
    rate_hz: 1000.0  # [Hz] plant step rate (1/dt)
    substeps: 2  # semi-implicit Euler substeps per step
    dynamics: "compiled"  # forward dynamics of the plant: pinocchio (Pinocchio's ABA and CRBA) or compiled (the same algorithms compiled with numba, the whole step in one call; equal to rounding, about 1e-15 relative, so runs differ in their bits)
    friction: true  # simulate joint friction
    friction_model: "stick_slip"  # plant friction law: stick_slip (Coulomb + stiction + Stribeck + viscous, exact sign law) or smooth (the tanh-smoothed viscous + Coulomb of the prior)
    coulomb_velocity_scale: 0.05  # [rad/s] tanh smoothing scale of Coulomb friction (smooth model; also the prior)
    stiction_ratio: 1.3  # breakaway over Coulomb level Ts/Tc (stick_slip)
    stribeck_velocity: 0.02  # [rad/s] Stribeck velocity v_s of the drop from Ts to Tc (stick_slip)
    coulomb_scale: [1.25, 0.8, 1.2, 0.75, 1.3, 0.8]  # plant Coulomb levels relative to RTB's (the prior's) per joint
    viscous_scale: [0.75, 1.3, 0.8, 1.25, 0.7, 1.2]  # plant viscous coefficients relative to RTB's per joint
    payload_mass: 0.0  # [kg] tool payload mass at payload_com (unknown to the a-priori model); 0 = none
    payload_com: [0.0, 0.0, 0.05]  # [m] payload centre of mass in the flange frame (tool0)
    encoder_counts: 1000.0  # [counts/rev] encoder counts per motor revolution: positions are quantised to 2π/(counts·|G_j|) rad; 0 = exact
    velocity_source: "drive"  # measured velocity: drive (backward difference of the counts, low-passed) or true (the exact state)
    velocity_cutoff_hz: 150.0  # [Hz] cutoff of the drive's first-order velocity low-pass; 0 = raw difference
    position_noise: 0.0  # [rad] std of measured-position noise
    velocity_noise: 0.0  # [rad/s] std of measured-velocity noise
    torque_noise: [0.488, 0.932, 0.447, 0.121, 0.1005, 0.1065]  # [N·m] std of the white actuator torque noise per step
    torque_ripple: [0.488, 0.932, 0.447, 0.121, 0.1005, 0.1065]  # [N·m] amplitude of the position-dependent torque ripple A·sin(k·G·q + φ)
    ripple_cycles: 12.0  # [1/rev] ripple periods k per motor revolution
    effort_source: "commanded"  # effort in /joint_states: commanded (the setpoint applied over the step, after latency and clamp), measured (applied torque + effort_noise) or applied (the true applied torque, ideal world)
    effort_noise: [0.488, 0.932, 0.447, 0.121, 0.1005, 0.1065]  # [N·m] std of the drive's torque measurement noise (effort_source measured)
    measurement_latency: 0.001  # [s] /joint_states published at t carries the measurement of t − latency (a multiple of 1/rate_hz)
    command_latency: 0.001  # [s] a command received at t acts from t + latency (a multiple of 1/rate_hz)
    stamp_jitter: 0.0  # [s] std of the /joint_states stamp error (clipped to ±0.45 step)
    drop_probability: 0.0  # probability that a /joint_states message is dropped
    seed: 0  # seed of all plant randomness (sensor, actuator, ripple phase, timing)
    start_on_trajectory: true  # start at rest at the first point of the controller's desired trajectory (else at initial_position)
    initial_position: [0.0, 0.7853981633974483, -3.141592653589793, 0.0, 0.7853981633974483, 0.0]  # [rad] initial joint positions (at rest) when start_on_trajectory is false
    command_timeout: 0.05  # [s] apply zero torque when no command arrived for this long
    loop_nice: -10  # nice value of the ROS node's 1 kHz plant thread (negative = more CPU share than other processes; needs CAP_SYS_NICE, else left unchanged with a warning); not used by invdyn
controller:
  ros__parameters:
    joint_names: ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6"]  # joint names
    control: "pd_feedforward"  # control law
    rate_hz: 1000.0  # [Hz] control rate
    reference_rate_hz: 100.0  # [Hz] rate of /reference
    kp: [90.0, 110.0, 25.0, 5.0, 4.5, 5.0]  # [N·m/rad] PD position gains (pd_feedforward, pd)
    kd: [36.0, 44.0, 9.5, 1.9, 1.7, 1.9]  # [N·m·s/rad] PD velocity gains (pd_feedforward, pd)
    ct_kp: [25.0, 25.0, 25.0, 25.0, 25.0, 25.0]  # [1/s²] computed-torque position gains
    ct_kd: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0]  # [1/s] computed-torque velocity gains
    effort_limits: [97.6, 186.4, 89.4, 24.2, 20.1, 21.3]  # [N·m] torque command clamp
    trajectory: "asterisk"  # desired trajectory
    asterisk:
      n_rays: 8  # number of strokes of the star
      ray_length: 0.1  # [m] stroke length
      stroke_duration: 0.8  # [s] time of one out-and-back stroke
    sines:
      period: 10.0  # [s] period of the sum-of-sines trajectory
      seed: 0  # seed of the sum-of-sines trajectory
    model_error: 0.1  # relative error of the a-priori model used for M̂(q)
    model_error_scope: "full"  # what the a-priori model gets wrong: full (masses, inertias, friction, motor inertias, centres of mass) or paper (masses, inertias, friction)
    model_seed: 0  # seed of the a-priori model error
learner:
  ros__parameters:
    joint_names: ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6"]  # joint names in learner order; messages are mapped by name
    learner: "sogp"  # learning algorithm (none = the rigid-body prior alone, rls = the prior identified online by prior_rls alone, no GP)
    prior: "full"  # prior mean: full rigid-body inverse dynamics, gravity only, or zero
    prior_adaptation: "rls"  # identify the SOGP learner's rigid-body prior online (rls: Bayesian linear regression on the inertial, armature and friction parameters, prior_rls.*; no effect with prior none)
    prior_rls:
      relative_std: 0.2  # prior std of each a-priori parameter relative to its value (plus absolute floors, docs/learner.md)
      noise_std: 10.0  # [N·m] label noise std per joint assumed by the parameter identification
      stiction_velocity: 0.02  # [rad/s] joint rows with |qd| below this are not used by the identification (set-valued torque at rest under stiction)
      refresh_samples: 500  # [samples] the SOGP takes the identified prior every this many samples (all joints rebuilt on the replay buffer against it, swapped in together; 0 = never)
    prior_friction: true  # add the a-priori friction model to the full prior (simulation only)
    urdf_path: ""  # URDF of the robot for the rigid-body prior; empty = the shipped a-priori Puma 560 (config/puma560_apriori.urdf) in the ROS node, the same model built in code (with asymmetric Coulomb friction) in the runner
    prior_armature: [0.8135795454940444, 2.336603666055297, 0.6269509577891532, 0.19438893848473643, 0.1613911085740623, 0.20520762389218222]  # [kg·m²] motor inertia G²·Jm added to the URDF prior (URDF has no field for it; default: that of the shipped a-priori model); empty = none
    prior_coulomb_velocity_scale: 0.05  # [rad/s] tanh scale of the Coulomb friction in the URDF prior
    model_error: 0.1  # relative error of the a-priori inertial and friction parameters (simulation only)
    model_error_scope: "full"  # what the a-priori model gets wrong: full (masses, inertias, friction, motor inertias, centres of mass) or paper (masses, inertias, friction); simulation only
    model_seed: 0  # seed of the a-priori model error
    update_rate_hz: 100.0  # [Hz] learner tick rate
    sample_window: 0.08  # [s] window of the zero-phase training-sample fit on the message stamps (samples are half a window old)
    sample_source: "position"  # signal differentiated for the acceleration: quantised but unlagged positions, or the drive velocities
    sample_min_messages: 8  # [messages] a sample window with fewer messages gives no sample (counted)
    acceleration_half_window: 0  # [messages] deprecated: 0 = use sample_window; h > 0 = the old estimator over 2h + 1 messages (velocity fit, mean of the two centre efforts)
    diagnostics_rate_hz: 1.0  # [Hz] rate of /learner/diagnostics
    learning_enabled: true  # learn from incoming samples
    model_path: ""  # start from this saved model (.npz), if set
    save_path: "learner_model.npz"  # where ~/save_model writes the model (.npz)
    sogp:
      max_basis: 35  # maximum number of basis vectors
      tolerance: 0.001  # novelty tolerance relative to k(x, x) for a full update
      kernel: "ard"  # covariance function
      noise: 0.01  # [(N·m)²] initial noise variance
      amplitude: 1.0  # [(N·m)²] initial kernel amplitude θ1
      length_scale: 1.0  # [scaled input units] initial length scale ℓ (θ2 = 1/(2ℓ²))
      adapt_hyperparameters: true  # adapt hyperparameters online (one NCG segment per tick)
      window: 50  # [samples] recent samples added to the BVs in the hyperparameter objective
      replay_size: 3000  # [samples] recent samples kept to rebuild a model after a hyperparameter swap (0 = rebuild at once from the basis vectors and the window)
      rebuild_updates_per_tick: 20  # [updates] SOGP updates per tick spent on a pending rebuild (the old model serves until it is done)
      split_evaluations: false  # spread each of the hyperparameter optimiser's NLML evaluations over 4 ticks and a run's snapshot over 1 (same optimiser path, more ticks): bounds a tick for learning at ~1 kHz
      swap_threshold: 0.1  # [log units] install new hyperparameters only if one differs from the model's by more than this in log space
      friction_features: 0.1  # [rad/s] velocity scale v of the GP inputs tanh(qd/v) added for Coulomb friction (0 = off)
      min_noise_ratio: 0.01  # noise floor of the hyperparameter optimiser relative to the kernel amplitude (σ_n² >= ratio·θ1; 0 = none)
      compiled: true  # run the SOGP updates in compiled numba kernels when numba is importable (false = numpy reference path)
      blas_threads: 1  # [threads] limit the process's BLAS/OpenMP thread pools to this many threads (0 = leave them unchanged)
      stuck_velocity: 0.0  # [rad/s] a joint whose velocity stays below this for ±stuck_horizon around a sample is stuck: its label is not learned (set-valued under stiction); 0 = learn all
      stuck_horizon: 0.04  # [s] time around a sample over which a stuck joint stays below stuck_velocity (|qd| + |qdd|·horizon <= stuck_velocity)
      std_guard: 1.0  # exponent k of the predictive-std guard: the GP correction is scaled by (1 - var/amplitude)^k so an unsure GP falls back to the prior (0 = off)
    lwpr:
      init_d: 25.0  # initial distance metric D = init_d·I
      init_alpha: 50.0  # initial metric learning rate
      w_gen: 0.1  # activation below which a field is created
    spgp:
      n_pseudo: 35  # number of pseudo-inputs M
      retrain_period_samples: 1000  # [samples] retrain in batch every this many samples
      max_iter: 100  # optimiser iterations per retraining
invdyn:
  ros__parameters:
    duration: 64.0  # [s] simulated run length (default 10 cycles)
    record: true  # record all topics to run.mcap
    plots: true  # write PNG plots
    progress: true  # show a progress bar
    heldout_duration: 0.0  # [s] after the run, play the held-out motion (smooth random joint motion) with learning off for this long, from the next cycle boundary; 0 = off
    heldout_seed: 0  # seed of the held-out motion

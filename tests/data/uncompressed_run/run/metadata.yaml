rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    gait: "# Gait file; layout documented in biped_controller/core/gait.py\nformat:
      biped-gait/1\nname: nominal\ntheta_plus: 0.19573752053674143\ntheta_minus: -0.18\n\
      correction_blend: 0.5\nleg:\n  stance_roll:\n  - -0.09641505154768278\n  - -0.10476734182490213\n\
      \  - -0.10382838735295231\n  - -0.09529717720276305\n  stance_knee:\n  - -0.05\n\
      \  - -0.09431800605536639\n  - -0.009086089705927305\n  - -0.15\n  stance_hip_pitch:\n\
      \  - 0.3061334263386806\n  - 0.09643766015141798\n  - 0.13801871190865128\n\
      \  - -0.021519806856844487\n  stance_hip_roll:\n  - 0.09258646428937897\n  -
      0.03732746112715912\n  - 0.0483036481974657\n  - 0.09529717720276305\n  swing_hip_roll:\n\
      \  - 0.09529717720276305\n  - 0.25001379092797305\n  - 0.12889165917635012\n\
      \  - 0.09258646428937897\n  swing_hip_pitch:\n  - 0.021519806856844487\n  -
      0.20591760779086626\n  - -0.8697809399548757\n  - -0.3061334263386806\n  swing_knee:\n\
      \  - 0.15\n  - 0.410308262180833\n  - 1.3109570016142045\n  - 0.05\narm:\n \
      \ hand_x:\n  - 0.35\n  - 0.3386901136865218\n  - 0.3487015745309434\n  - 0.35\n\
      \  hand_y:\n  - 0.0\n  - 0.017199484177916606\n  - 0.005211531152699813\n  -
      0.0\n  hand_z:\n  - -0.15\n  - -0.14314288576147233\n  - -0.15249273562495383\n\
      \  - -0.15\nstart:\n  stance: left\n  q:\n  - -0.011762551389934872\n  - -0.17073752054044647\n\
      \  - -0.09641505154788846\n  - -0.04999999999395239\n  - 0.3061334263358293\n\
      \  - 0.09258646428923761\n  - 0.09529717720297852\n  - 0.021519806857595077\n\
      \  - 0.15000000000067293\n  - -0.03148510885508162\n  - 1.2922148188371316\n\
      \  - -1.77600889083916\n  dq:\n  - 1.0144743285405693\n  - 0.38358659026530134\n\
      \  - -0.4417860399424712\n  - 1.2206656599713133\n  - -1.8816613664327915\n\
      \  - 1.0678355884112884\n  - -0.874917679374776\n  - 0.37191787138108046\n \
      \ - 1.7680372736197933\n  - -1.6882068504144585\n  - -0.2557119404582494\n \
      \ - 0.4798536968414644\nmeasured:\n  fingerprint: sha256:65eef405275391fd09f912c10f7765ffa3993ab0b8b39cd7c45280904108cb73\n\
      \  gait: nominal\n  residual: 4.917365102754541e-13\n  yaw_neutral_multiplier:
      -1.0000000003434661\n  largest_multiplier: 0.7493826565240329\n  step_multipliers:\n\
      \  - - 0.7493826565240329\n    - 0.0\n  - - 0.18747793221819822\n    - 0.0\n\
      \  - - -0.06320206890142707\n    - -0.10822127686253882\n  - - -0.06320206890142707\n\
      \    - 0.10822127686253882\n  - - 0.06414828625923547\n    - -0.10531662883311137\n\
      \  - - 0.06414828625923547\n    - 0.10531662883311137\n  - - -0.06039389774871258\n\
      \    - 0.1042060633270535\n  - - -0.06039389774871258\n    - -0.1042060633270535\n\
      \  - - -7.111114868384195e-08\n    - 0.0\n  - - 2.2928127087691428e-08\n   \
      \ - 3.34577199101178e-08\n  - - 2.2928127087691428e-08\n    - -3.34577199101178e-08\n\
      \  - - -7.773700571948351e-09\n    - 0.0\n  - - 5.879854016309502e-10\n    -
      4.458623730182015e-09\n  - - 5.879854016309502e-10\n    - -4.458623730182015e-09\n\
      \  - - 2.3031667399927e-09\n    - 0.0\n  - - -1.2320548505590012e-09\n    -
      0.0\n  - - 6.005464597112976e-10\n    - 0.0\n  - - -1.4957547141548723e-10\n\
      \    - 2.602092234269349e-10\n  - - -1.4957547141548723e-10\n    - -2.602092234269349e-10\n\
      \  - - -2.0915445269097272e-10\n    - 0.0\n  - - 7.099285488582397e-11\n   \
      \ - 0.0\n  - - -2.1272416796421613e-12\n    - 2.0824433466912897e-11\n  - -
      -2.1272416796421613e-12\n    - -2.0824433466912897e-11\n  stride_multipliers_abs:\n\
      \  - 0.5615743658990167\n  - 0.03514797506881133\n  - 0.01570634627917902\n\
      \  - 0.01570634627917902\n  - 0.015206594938768163\n  - 0.015206594938768163\n\
      \  - 0.014506326519403836\n  - 0.014506326519403836\n  - 5.056795467135477e-15\n\
      \  - 1.6451180333332225e-15\n  - 1.6451180333332225e-15\n  - 6.043042058231013e-17\n\
      \  - 2.0225052399873298e-17\n  - 2.0225052399873298e-17\n  - 5.304577032208602e-18\n\
      \  - 1.5179591547859628e-18\n  - 3.6065605027177323e-19\n  - 9.008166160561377e-20\n\
      \  - 9.008166160561377e-20\n  - 4.3745585080460346e-20\n  - 5.03998544483966e-21\n\
      \  - 4.381821863814887e-22\n  - 4.381821863814887e-22\n  step_period: 0.5226192887948371\n\
      \  step_length: 0.30156947257190353\n  step_width: 0.042578755467837834\n  speed:
      0.5770347153992801\n  heading_sensitivity: 8.087916620880264e-07\n  heading_force_step:
      0.25\n  margins:\n    torque: 24.839341739203427\n    friction: 99.27859091430999\n\
      \    normal_force: 237.57643969454693\n    impulse: 1.6915788651495571\n   \
      \ theta_rate: 0.561023618329058\n    clearance: 0.06135576615780002\n    condition:
      681.7152161438366\n  fixed_point:\n    q:\n    - -0.011762551389934872\n   \
      \ - -0.17073752054044647\n    - -0.09641505154788846\n    - -0.04999999999395239\n\
      \    - 0.3061334263358293\n    - 0.09258646428923761\n    - 0.09529717720297852\n\
      \    - 0.021519806857595077\n    - 0.15000000000067293\n    - -0.03148510885508162\n\
      \    - 1.2922148188371316\n    - -1.77600889083916\n    dq:\n    - 1.0144743285405693\n\
      \    - 0.38358659026530134\n    - -0.4417860399424712\n    - 1.2206656599713133\n\
      \    - -1.8816613664327915\n    - 1.0678355884112884\n    - -0.874917679374776\n\
      \    - 0.37191787138108046\n    - 1.7680372736197933\n    - -1.6882068504144585\n\
      \    - -0.2557119404582494\n    - 0.4798536968414644\n  optimization:\n    success:
      false\n    message: Iteration limit reached\n    iterations: 40\n    evaluations:
      1812\n    wall_time: 192.10576795900124\n    cost: 0.763868898207644\n    effort:
      1708.1768685790175\n    heading_sensitivity: 7.312770744505315e-08\n    speed:
      0.5770096461918023\n    fixed_point_residual: 5.1755828217362823e-05\n    worst_margin:
      0.0413392011973895\n    initial_gait: first_walk\n    requirements:\n      speed:
      0.577\n      heading_weight: 1.0\n      torque_margin: 5.0\n      friction_margin:
      0.2\n      min_normal_force: 50.0\n      min_clearance: 0.02\n      min_theta_rate:
      0.2\n      max_condition: 2000.0\n      force_step: 0.25\n      samples: 41\n"
    scenario: "# The steering experiment of the paper (section V-B, Fig. 2), the default
      of `biped run`.\n# The leader starts at the shipped gait's speed along +x, speeds
      up by 13 %, turns left by\n# about 0.5 rad through a 0.7 m passage between two
      obstacles, turns back to +x and slows to\n# its starting speed. The last 13
      s (about 25 steps) let the biped settle on a forced cycle.\n# Units: m, s, m/s,
      N/m, N s/m, Hz.\nscenario: steering\ngait: nominal                   # the paper's
      gait (the default is follow)\nduration: 30.0                  # s of sim time
      (60 steps)\ncontrol_rate: 1000.0            # Hz\nleader:\n  stiffness: 10.0\
      \               # K_L [N/m] (paper V-B)\n  damping: 2.0                  # N_L
      [N s/m]\n  path:\n    # m in odom; the first point is where the biped's hand
      starts\n    waypoints: [[0.31, -0.05], [2.0, -0.05], [4.0, -0.05], [5.5, 0.3],
      [7.0, 1.0],\n                [8.5, 1.7], [10.0, 2.05], [11.5, 2.15], [14.0,
      2.15], [30.0, 2.15]]\n  # [t s, v m/s]: the gait's speed, up to 0.65 m/s from
      3 s to 6 s, back down from 13 s to 16 s\n  speed: [[0.0, 0.577], [3.0, 0.577],
      [6.0, 0.65], [13.0, 0.65], [16.0, 0.577]]\nobstacles:                      #
      the passage between them is 0.71 m wide\n  - circle: {center: [7.3, -0.1], radius:
      0.7}\n  - circle: {center: [6.8, 1.85], radius: 0.6}\n"
  duration:
    nanoseconds: 0
  files:
  - duration:
      nanoseconds: 0
    message_count: 190
    path: run.mcap
    starting_time:
      nanoseconds_since_epoch: 9223372036854775807
  message_count: 190
  relative_file_paths:
  - run.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 9223372036854775807
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 20
    topic_metadata:
      name: /clock
      offered_qos_profiles: []
      serialization_format: cdr
      type: rosgraph_msgs/msg/Clock
      type_description_hash: 
        RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
  - message_count: 20
    topic_metadata:
      name: /joint_states
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 20
    topic_metadata:
      name: /odom
      offered_qos_profiles: []
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: 
        RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  - message_count: 20
    topic_metadata:
      name: /hand/odom
      offered_qos_profiles: []
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: 
        RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  - message_count: 20
    topic_metadata:
      name: /l_sole/wrench
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/WrenchStamped
      type_description_hash: 
        RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77
  - message_count: 20
    topic_metadata:
      name: /r_sole/wrench
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/WrenchStamped
      type_description_hash: 
        RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77
  - message_count: 0
    topic_metadata:
      name: /footstep
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  - message_count: 2
    topic_metadata:
      name: /biped/status
      offered_qos_profiles: []
      serialization_format: cdr
      type: diagnostic_msgs/msg/DiagnosticArray
      type_description_hash: 
        RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
  - message_count: 20
    topic_metadata:
      name: /joint_commands
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 20
    topic_metadata:
      name: /leader/wrench
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/WrenchStamped
      type_description_hash: 
        RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77
  - message_count: 20
    topic_metadata:
      name: /leader/intended_pose
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  - message_count: 0
    topic_metadata:
      name: /cmd_vel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/Twist
      type_description_hash: 
        RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a
  - message_count: 2
    topic_metadata:
      name: /tf
      offered_qos_profiles: []
      serialization_format: cdr
      type: tf2_msgs/msg/TFMessage
      type_description_hash: 
        RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087
  - message_count: 1
    topic_metadata:
      name: /tf_static
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 4294967295
          sec: 2147483647
        depth: 1
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 4294967295
          sec: 2147483647
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 4294967295
          sec: 2147483647
        reliability: reliable
      serialization_format: cdr
      type: tf2_msgs/msg/TFMessage
      type_description_hash: 
        RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087
  - message_count: 1
    topic_metadata:
      name: /robot_description
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 4294967295
          sec: 2147483647
        depth: 1
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 4294967295
          sec: 2147483647
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 4294967295
          sec: 2147483647
        reliability: reliable
      serialization_format: cdr
      type: std_msgs/msg/String
      type_description_hash: 
        RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
  - message_count: 4
    topic_metadata:
      name: /markers
      offered_qos_profiles: []
      serialization_format: cdr
      type: visualization_msgs/msg/MarkerArray
      type_description_hash: 
        RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf
  - message_count: 0
    topic_metadata:
      name: /impact_impulse
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/Vector3Stamped
      type_description_hash: 
        RIHS01_d4829622288cbb443886e7ea94ea5671a3b1be6bab4ad04224432a65f7d7887a
  version: 9

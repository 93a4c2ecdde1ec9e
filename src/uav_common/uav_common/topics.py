"""
Topic names and QoS of the UAV guidance stack, named once for every node.

Names are relative (remappable, namespace-able), except ``/clock``. QoS is described here as
plain data so that pure code and the README can use it; :mod:`uav_common.qos_ros` turns each
entry into an ``rclpy`` ``QoSProfile``.
"""

#: Frame of the simulator's odometry, the planned paths and the obstacle feed.
MAP_FRAME = 'map'
#: Lockstep acknowledgements (std_msgs/Header, uav_sim.sim_node): frame_id of a step answered,
#: of a step on which an interrupt point was issued, and of a new path held. An ack or a
#: lockstep command without a frame_id is a stranger's and is not counted as an answer.
STEP_FRAME = 'step'
INTERRUPT_FRAME = 'interrupt'
PATH_FRAME = 'path'
PLANNED_PATH = 'planned_path'            # nav_msgs/Path, latched
PLANNED_PATH_PH = 'planned_path/ph'      # nav_msgs/Path of control points, latched (exact)
PLANNER_STATUS = 'ph_planner/status'     # diagnostic_msgs/DiagnosticArray
GOAL_POSE = 'goal_pose'                  # geometry_msgs/PoseStamped, reliable volatile
INTERRUPT_POINT = 'interrupt_point'      # nav_msgs/Path (detection pose, vias, Q), latched
AVOIDER_STATUS = 'vo_avoider/status'     # diagnostic_msgs/DiagnosticArray
AVOIDER_STEP = 'vo_avoider/step'         # std_msgs/Header, lockstep acknowledgement
AVOIDER_INTENT = 'vo_avoider/intent'     # std_msgs/Header: another vehicle's path held
ODOM = 'uav/odom'                        # nav_msgs/Odometry
CMD = 'uav/cmd'                          # geometry_msgs/TwistStamped
TRACKING_ERROR = 'tracker/errors'        # std_msgs/Float64MultiArray
TRACKER_STATUS = 'tracker/status'        # diagnostic_msgs/DiagnosticArray
OBSTACLES = 'obstacles'                  # sensor_msgs/PointCloud2 (layout in obstacles.py)
MARKERS = 'uav_sim/markers'              # visualization_msgs/MarkerArray
MISSION_STATUS = 'uav_sim/mission_status'  # diagnostic_msgs/DiagnosticArray
CLOCK = '/clock'                         # rosgraph_msgs/Clock
# Lockstep handshake (README, uav-mission): per-step acks and the orchestrator's go.
TRACKER_STEP = 'tracker/step'            # std_msgs/Header, reliable transient local, depth 10
START = 'uav_sim/start'                  # std_msgs/Empty, latched
# The manager's bond (uav_common.managed_ros): uav-mission beats, its nodes watch.
HEARTBEAT = '/uav_mission/heartbeat'     # std_msgs/Header, reliable volatile, every 0.5 s

#: QoS kinds: reliability, durability, depth.
LATCHED = {'reliability': 'reliable', 'durability': 'transient_local', 'depth': 1}
STATE = {'reliability': 'reliable', 'durability': 'volatile', 'depth': 10}
COMMAND = {'reliability': 'reliable', 'durability': 'volatile', 'depth': 10}
STATUS = {'reliability': 'reliable', 'durability': 'volatile', 'depth': 10}
SENSOR = {'reliability': 'reliable', 'durability': 'volatile', 'depth': 10}
#: The tracker's errors (the cross-track figures of results and bags) and commands: transient
#: local (their readers in the stack are volatile and take only new samples), so a
#: recorder whose reader matched the writer late (discovery is per endpoint pair: the graph
#: can show the recorder's reader before the tracker's writer has matched it) still gets the
#: steps before, from the writer's history (WRITER_DEPTH). A fleet bag whose recorder was
#: stopped for 1.5 s at the start missed 575 of 616 error records of one vehicle when volatile.
RECORD = {'reliability': 'reliable', 'durability': 'transient_local', 'depth': 10}
#: The avoider's acknowledgements of other vehicles' paths (fleet intent): kept for a late
#: reader, as the tracker's path acks (the first ones come before the simulator starts).
INTENT_ACK = {'reliability': 'reliable', 'durability': 'transient_local', 'depth': 10}
#: History depth of the publishers of the flight's streams (odometry, commands, tracking
#: errors, the obstacle feed): a reliable KEEP_LAST writer overwrites a sample that a slow
#: reader has not acknowledged once its history is full, and a lockstep flight runs several
#: times faster than real time (about 350 steps/s of wall time for two UAVs), so a recorder
#: descheduled for 50 ms lost 9 odometry messages in the middle of a bag with 10, a CI run lost
#: 51 with 200, and a recorder stopped (SIGSTOP) for 1.5 s mid-flight lost 244 with 200 and
#: none with 5000 (about 14 s of wall time; the memory a lagging reader then costs the writer
#: was not measured). Readers keep their depth (a late controller takes the newest, not a
#: backlog). uav-mission also waits at the end for its recorder to catch up (orchestrator).
WRITER_DEPTH = 5000
#: Reader depth of the latched streams (the writers keep 1): room for every writer's last one.
LATCHED_READER_DEPTH = 10

"""The task-space reference vector: what a task reference source sends and an OSC reads, as one
port `task_reference` (one read per controller tick instead of seven; the source also splits it
into the named ports `pose_desired`, … for loggers, drawings and the safety monitor).

    [pose_desired (p [m]; quaternion wxyz) 7 | velocity_desired [v; ω] 6 |
     acceleration_desired [a; α] 6 | force_desired (world [f; m]) 6 |
     force_selection (0/1 in the task frame) 6 | force_active 1 | task_frame (R_WT row-major) 9 |
     null_posture [q_rest; q̇_rest] 14 | contact_time (t_c or −1) 1 | approach_failed (0/1) 1]
"""

from pa10_drake.common.records import Layout, Size

# (name, size) in order: the one declaration of the vector
TASK_REFERENCE_FIELDS = (
    ("pose_desired", 7), ("velocity_desired", 6), ("acceleration_desired", 6),
    ("force_desired", 6), ("force_selection", 6), ("force_active", 1), ("task_frame", 9),
    ("null_posture", 14), ("contact_time", 1), ("approach_failed", 1),
)
TASK_REFERENCE = Layout("TaskReference", TASK_REFERENCE_FIELDS)
TASK_REFERENCE_SIZE = Size(TASK_REFERENCE)

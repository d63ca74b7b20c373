# --- step: task_model ---
task_model = setup_placeholder_model()
# --- step: tracking_model ---
tracking_model = setup_arm_model(arm_type)
# --- step: task_controller ---
import numpy as np
# The end effector's path across the strip at its start orientation (the tip 0.14 m below it), after 0.5 s of pressing
task_controller = CartesianInterpolationController(
    waypoints=np.array([[3.142, 1.929e-11, 1.571, 0.5, -0.2, 0.24],
                        [3.142, 1.929e-11, 1.571, 0.5, 0.2, 0.24]]),
    duration=4, start_time=0.5, profile="minimum_jerk")
# --- step: tracking_controller ---
import numpy as np
# Hybrid pose/force control: world z (the board's normal) force-controlled, the other five axes follow
# the path; stiff rotation against the tip's friction (Kd T = 0.28 and 0.1 at 1 kHz); the dynamically
# consistent null space (the contact wrench must not drive the self-motion)
tracking_controller = PoseForceController(tracking_model, force_control_axis_mask=[0, 0, 0, 0, 0, 1],
    pose_stiffness=np.array([20000, 20000, 20000, 2500, 2500, 2500]),
    pose_damping=np.array([280, 280, 280, 100, 100, 100]))
# --- step: task_converter ---
import numpy as np
# no functions: the path's clock is the measured time
# --- step: tracking_converter ---
import numpy as np
def target_pose(task_pose, controller_parameters):
    # the path's position at the start's exact orientation (the opening rounds the pose to 4 digits)
    pose = np.array(task_pose)
    pose[0:3] = controller_parameters["initial_ee_pose"][0:3]
    return pose

def target_twist(task_twist):
    return task_twist

def wrench(task_progress):
    # the desired wrench (rotation first): pressing down on the board
    return np.array([0.0, 0.0, 0.0, 0.0, 0.0, -5])
# --- step: metrics ---
import numpy as np
def normal_force(measured_ee_wrench):
    return measured_ee_wrench[5]

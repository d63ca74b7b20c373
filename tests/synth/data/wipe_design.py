# --- step: task_model ---
task_model = setup_placeholder_model()
# --- step: tracking_model ---
tracking_model = setup_arm_model(arm_type)
# --- step: task_controller ---
import numpy as np
# The end effector's path across the strip (the eraser's tip 0.14 m below it, on the board at z = 0.1 m), top-down
# (rpy [pi, 0, pi/2]: approach along world -z, x along world +y), from y = -0.2 to y = 0.2 after 0.5 s of pressing
task_controller = CartesianInterpolationController(
    waypoints=np.array([[3.141592653589793, 0, 1.5707963267948966, 0.5, -0.2, 0.24],
                        [3.141592653589793, 0, 1.5707963267948966, 0.5, 0.2, 0.24]]),
    duration=4.0, start_time=0.5, profile="minimum_jerk")
# --- step: tracking_controller ---
import numpy as np
# Hybrid pose/force control: world z (the board's normal) force-controlled, the other five axes follow the path.
# Stiff rotation: the friction at the tip 0.14 m below the end effector tilts a soft wrist and the tip lags
# (Kd T = 0.28 and 0.1 at 1 kHz: sampled-data safe). The dynamically consistent null space (the default): the
# contact wrench, which the controller does not model, must not drive the self-motion.
tracking_controller = PoseForceController(tracking_model, force_control_axis_mask=[0, 0, 0, 0, 0, 1],
                                          pose_stiffness=np.array([20000, 20000, 20000, 2500, 2500, 2500]),
                                          pose_damping=np.array([280, 280, 280, 100, 100, 100]))
# --- step: task_converter ---
import numpy as np
# no functions: the path's clock is the measured time
# --- step: tracking_converter ---
import numpy as np
def target_pose(task_pose):
    return task_pose

def target_twist(task_twist):
    return task_twist

def wrench(task_progress):
    # the desired wrench [0, 0, 0, 0, 0, -F], F = 5 N (rotation first): pressing down on the board
    return np.array([0.0, 0.0, 0.0, 0.0, 0.0, -5.0])
# --- step: metrics ---
import numpy as np
def normal_force(measured_ee_wrench):
    return measured_ee_wrench[5]

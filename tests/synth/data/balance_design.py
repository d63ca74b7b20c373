# --- step: task_model ---
import numpy as np
# Cart-pole linearized about the upright pole. z = [y, theta, y', theta'], v = force on the cart along y.
# M: cart 0.1 kg + arm inertia along world y at the start pose 1.73268 kg (the cart is welded to the arm)
M = 1.8326758786807953
m = 0.01  # pole mass, kg
lc = 0.25  # pin to the pole's centre of mass, m
Ip = 0.00062500000000000001  # pole inertia about the pin, kg m^2
b = 0  # pin damping, N m s/rad
g = 9.81
# (M + m) y'' - m lc theta'' = F;  -m lc y'' + Ip theta'' = m g lc theta - b theta'
D = (M + m) * Ip - (m * lc) ** 2
A = np.array([[0, 0, 1, 0],
              [0, 0, 0, 1],
              [0, m * lc * m * g * lc / D, 0, -m * lc * b / D],
              [0, (M + m) * m * g * lc / D, 0, -(M + m) * b / D]])
B = np.array([[0], [0], [Ip / D], [m * lc / D]])
task_model = setup_linear_model(np.zeros(4), np.zeros(1), A, B,
                                state_names="y (m), theta (rad), y' (m/s), theta' (rad/s)",
                                input_names="F (N)")
# --- step: tracking_model ---
tracking_model = setup_arm_with_objects_model(arm_type, object_info)
# --- step: task_controller ---
import numpy as np
# Bryson-rule weights of [y, theta, y', theta'] and of the cart force
Q = np.diag([2500, 100, 11.1111, 1])
R = np.array([[1]])
task_controller = LQRController(task_model, Q, R)
# --- step: tracking_controller ---
tracking_controller = PoseForceController(tracking_model, force_control_axis_mask=[0, 0, 0, 0, 1, 0], velocity_weighted_redundancy=1)
# --- step: task_converter ---
import numpy as np
def x(measured_ee_pose, measured_ee_twist, measured_joint_states, controller_parameters):
    y0 = controller_parameters["initial_ee_pose"][4]
    pole = measured_joint_states["PolePin"]
    return np.array([measured_ee_pose[4] - y0, pole["positions"][0], measured_ee_twist[4],
                     pole["velocities"][0]])
# --- step: tracking_converter ---
import numpy as np
def target_pose(controller_parameters):
    return controller_parameters["initial_ee_pose"]

def wrench(task_u):
    w = np.zeros(6)
    w[4] = task_u[0]
    return w
# --- step: metrics ---

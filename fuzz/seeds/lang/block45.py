def task_state(measured_ee_pose, measured_body_poses, measured_ee_twist, measured_body_velocities):
    theta = measured_body_poses["pole"][1]
    x = measured_ee_pose[3]
    theta_dot = measured_body_velocities["pole"][1]
    x_dot = measured_ee_twist[3]
    return np.array([theta, x, theta_dot, x_dot])

def task_state(measured_body_poses):
    theta = measured_body_poses["pole"][1]
    return np.array([theta, 0.0])

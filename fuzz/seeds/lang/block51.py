metrics = ["pole_angle", "cart_position", "task_control_force"]

{"task_controller.Q": [[60, 0, 0, 0], [0, 10, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], "task_controller.R": [[0.3]]}

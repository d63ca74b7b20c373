task_controller = LQR(Q=np.diag([100.0, 10.0, 1.0, 1.0]), R=np.array([[0.1]]))

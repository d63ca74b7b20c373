task_controller = LQR(Q=np.diag([10, 1]), R=np.array([[1.0]]))

task_controller = LQR(Q=np.diag([100, 1, 10, 1]), R=np.array([[0.01]]))

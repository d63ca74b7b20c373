task_controller = LQR(Q=np.diag([100, 1]), R=np.array([[0.1]]))

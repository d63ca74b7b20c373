A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-15.7, 0, 0, 0], [0.98, 0, 0, 0]])
B = np.array([[0], [0], [1.6], [-1.0]])
task_model = LinearModel(A=A, B=B, C=np.eye(4), D=np.zeros((4, 1)))

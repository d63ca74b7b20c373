task_model = LinearModel(A=np.array([[0, 1], [15.7, 0]]), B=np.array([[0], [-1.6]]), C=np.eye(2), D=np.zeros((2, 1)))

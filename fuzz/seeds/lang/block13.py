tracking_controller = JointStiffness(stiffness=np.full(7, 40.0))

tracking_controller = PoseForceController(stiffness=np.diag([50, 50, 50, 800, 800, 800]),
                                          damping=np.diag([5, 5, 5, 60, 60, 60]),
                                          force_axes=[0, 0, 0, 1, 0, 0])

   tracking_controller = PoseForceController(force_axes=[0, 0, 0, 1, 0, 0])
   
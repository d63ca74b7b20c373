tracking_model = ArmModel()

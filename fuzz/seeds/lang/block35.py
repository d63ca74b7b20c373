<tracking_model>
tracking_model = ArmModel()

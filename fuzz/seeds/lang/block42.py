   tracking_model = ArmModel()
   
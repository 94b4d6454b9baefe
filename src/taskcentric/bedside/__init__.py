"""The bedside system (dissertation ch. 3): robotic bed, mobile manipulator, planner."""

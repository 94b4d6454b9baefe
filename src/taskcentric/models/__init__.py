"""MuJoCo models built from plain data: the person, the bed, the wheelchair, the robot."""

"""Inverse kinematics backends behind one protocol, Jacobians and dexterity."""
